// The subset of OMG IDL the wire contract uses (modules, structs with
// annotations, enums, primitive types, bounded strings, fixed arrays), read
// from idl/toehold.idl at run time: to write each type's schema into a
// recording as standalone ("flattened") IDL text, and to decode recorded XCDR1
// samples field by field for CSV export without compiled-in knowledge of
// the types.
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace toehold::services {

class IdlError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class IdlSchema {
 public:
  // `text`: IDL source; `source` names it in errors.
  static IdlSchema Parse(const std::string& text, const std::string& source = "<idl>");
  // The wire contract compiled into this build.
  static const IdlSchema& Builtin();
  static const std::string& BuiltinText();

  bool Has(const std::string& scoped_name) const { return decls_.count(scoped_name) > 0; }
  // Standalone IDL holding `scoped_name` (e.g. "toehold::msg::RobotState") and
  // every type it uses, dependencies first, inside their modules.
  std::string Flattened(const std::string& scoped_name) const;
  // Flattened member paths of a struct, e.g. "header.tick", "q[3]", "imu.orientation.w".
  std::vector<std::string> Columns(const std::string& scoped_name) const;
  // Decodes one CDR sample (with its 4-byte encapsulation header) into the
  // values of Columns(), as text. Throws IdlError for a short or
  // non-little-endian sample.
  // Enums come out as their enumerator names, or as numbers with enum_names = false.
  std::vector<std::string> Decode(const std::string& scoped_name, std::string_view cdr, bool enum_names = true) const;

 private:
  struct Member {
    std::string type;  // primitive name, "string", or a scoped type name
    std::string name;
    std::vector<uint32_t> dims;
    uint32_t bound = 0;  // for strings
    std::string annotations;
  };
  struct Decl {
    enum Kind { kStruct, kEnum } kind;
    std::string scoped;                // toehold::msg::Vector3
    std::vector<std::string> modules;  // toehold, msg
    std::string name;                  // Vector3
    std::vector<Member> members;       // struct
    std::vector<std::string> enumerators;
  };
  std::string Resolve(const std::string& type, const std::vector<std::string>& scope) const;
  void Deps(const std::string& scoped, std::vector<std::string>& order, std::map<std::string, bool>& seen) const;
  std::map<std::string, Decl> decls_;
};

}  // namespace toehold::services
