# deploy/ holds scripts; nothing to build yet.
