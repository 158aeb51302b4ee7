// Writes view.html: the replay data toehold-bag view decoded (JSON), the
// page's code (viewer.js) and three.js, bundled by esbuild into one file
// that opens from the file system with no network.
//
//   node deploy/tools/viewer/build.mjs --data replay.json --out view.html
import * as esbuild from "esbuild";
import { readFileSync, writeFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));

function arg(name) {
  const i = process.argv.indexOf(name);
  if (i < 0 || i + 1 >= process.argv.length) {
    console.error(`usage: node build.mjs --data replay.json --out view.html (missing ${name})`);
    process.exit(2);
  }
  return process.argv[i + 1];
}

const dataPath = arg("--data");
const outPath = arg("--out");
const data = readFileSync(dataPath, "utf8");
JSON.parse(data); // fail here, with the parser's message, rather than in the browser

const bundle = await esbuild.build({
  entryPoints: [join(here, "viewer.js")],
  bundle: true,
  write: false,
  minify: true,
  format: "iife",
  target: "es2020",
  legalComments: "none",
  logLevel: "error",
});
const code = bundle.outputFiles[0].text;

// Inside <script> only "</script" ends the element: escape "</" in both ("<\/" means the same in JSON and JS strings).
const html = `<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>Toehold replay</title>
<style>${readFileSync(join(here, "viewer.css"), "utf8")}</style>
</head>
<body>
<div id="view"></div>
<div id="hud"></div>
<div id="legend"></div>
<div id="controls">
  <button id="play" title="play / pause (space)">&#9654;</button>
  <input id="timeline" type="range" min="0" max="1" step="0.001" value="0">
  <span id="clock"></span>
  <select id="speed" title="playback speed">
    <option value="0.1">0.1&times;</option><option value="0.25">0.25&times;</option><option value="0.5">0.5&times;</option>
    <option value="1" selected>1&times;</option><option value="2">2&times;</option><option value="4">4&times;</option>
  </select>
</div>
<pre id="toehold-state" hidden></pre>
<script id="toehold-data" type="application/json">${data.replaceAll("</", "<\\/")}</script>
<script>${code.replaceAll("</script", "<\\/script")}</script>
</body>
</html>
`;
try {
  writeFileSync(outPath, html);
} catch (e) {
  console.error(`build.mjs: cannot write ${outPath}: ${e.message}`);
  process.exit(1);
}
