#include "toehold/services/idl_schema.hpp"

#include <cctype>
#include <cstring>
#include <functional>
#include <iomanip>
#include <set>
#include <sstream>

#include "toehold_idl_text.hpp"  // generated: kToeholdIdlText

namespace toehold::services {

namespace {

const std::map<std::string, int> kPrimitiveSize = {
    {"boolean", 1}, {"octet", 1},         {"char", 1},   {"short", 2},     {"unsigned short", 2},     {"long", 4},
    {"float", 4},   {"unsigned long", 4}, {"double", 8}, {"long long", 8}, {"unsigned long long", 8},
};

class Lexer {
 public:
  Lexer(const std::string& text, const std::string& source) : t_(text), source_(source) {}

  std::string Next() {
    Skip();
    if (i_ >= t_.size()) return {};
    const char c = t_[i_];
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '_') {
      size_t j = i_;
      while (j < t_.size() && (std::isalnum(static_cast<unsigned char>(t_[j])) || t_[j] == '_')) ++j;
      std::string w = t_.substr(i_, j - i_);
      i_ = j;
      return w;
    }
    if (c == ':' && i_ + 1 < t_.size() && t_[i_ + 1] == ':') {
      i_ += 2;
      return "::";
    }
    ++i_;
    return std::string(1, c);
  }
  std::string Peek() {
    const size_t save = i_;
    std::string w = Next();
    i_ = save;
    return w;
  }
  void Expect(const std::string& what) {
    const std::string got = Next();
    if (got != what) Fail("expected '" + what + "', got '" + got + "'");
  }
  [[noreturn]] void Fail(const std::string& msg) const {
    int line = 1;
    for (size_t k = 0; k < i_ && k < t_.size(); ++k) line += t_[k] == '\n';
    throw IdlError(source_ + ":" + std::to_string(line) + ": " + msg);
  }

 private:
  void Skip() {
    for (;;) {
      while (i_ < t_.size() && std::isspace(static_cast<unsigned char>(t_[i_]))) ++i_;
      if (t_.compare(i_, 2, "//") == 0) {
        while (i_ < t_.size() && t_[i_] != '\n') ++i_;
      } else if (t_.compare(i_, 2, "/*") == 0) {
        const size_t e = t_.find("*/", i_ + 2);
        i_ = e == std::string::npos ? t_.size() : e + 2;
      } else if (i_ < t_.size() && t_[i_] == '#') {  // preprocessor lines
        while (i_ < t_.size() && t_[i_] != '\n') ++i_;
      } else {
        return;
      }
    }
  }
  const std::string& t_;
  std::string source_;
  size_t i_ = 0;
};

std::string Join(const std::vector<std::string>& parts, const std::string& sep) {
  std::string s;
  for (size_t i = 0; i < parts.size(); ++i) s += (i ? sep : "") + parts[i];
  return s;
}

// XCDR1 little-endian reader: primitives aligned to their size (at most 8)
// from the start of the payload, after the 4-byte encapsulation header.
class CdrIn {
 public:
  explicit CdrIn(std::string_view payload) : p_(payload) {}
  void Align(size_t n) {
    const size_t a = std::min<size_t>(n, 8);
    pos_ = (pos_ + a - 1) / a * a;
  }
  uint64_t Unsigned(size_t n) {
    Align(n);
    Need(n);
    uint64_t v = 0;
    for (size_t i = 0; i < n; ++i) v |= static_cast<uint64_t>(static_cast<uint8_t>(p_[pos_ + i])) << (8 * i);
    pos_ += n;
    return v;
  }
  std::string_view Bytes(size_t n) {
    Need(n);
    std::string_view v = p_.substr(pos_, n);
    pos_ += n;
    return v;
  }

 private:
  void Need(size_t n) const {
    if (pos_ + n > p_.size()) {
      throw IdlError("CDR sample too short: need " + std::to_string(pos_ + n) + " bytes of payload, have " +
                     std::to_string(p_.size()));
    }
  }
  std::string_view p_;
  size_t pos_ = 0;
};

}  // namespace

IdlSchema IdlSchema::Parse(const std::string& text, const std::string& source) {
  IdlSchema s;
  Lexer lx(text, source);
  std::vector<std::string> scope;
  std::string pending_annotations;
  for (;;) {
    std::string w = lx.Next();
    if (w.empty()) break;
    if (w == "@") {
      pending_annotations += "@" + lx.Next() + " ";
      continue;
    }
    if (w == "module") {
      scope.push_back(lx.Next());
      lx.Expect("{");
      continue;
    }
    if (w == "}") {
      if (scope.empty()) lx.Fail("unbalanced '}'");
      scope.pop_back();
      lx.Expect(";");
      continue;
    }
    if (w == "enum" || w == "struct") {
      Decl d;
      d.kind = w == "enum" ? Decl::kEnum : Decl::kStruct;
      d.name = lx.Next();
      d.modules = scope;
      d.scoped = Join(scope, "::") + (scope.empty() ? "" : "::") + d.name;
      lx.Expect("{");
      if (d.kind == Decl::kEnum) {
        for (;;) {
          std::string e = lx.Next();
          if (e == "}") break;
          if (e == ",") continue;
          d.enumerators.push_back(e);
        }
      } else {
        for (;;) {
          std::string t = lx.Next();
          if (t == "}") break;
          Member m;
          while (t == "@") {
            m.annotations += "@" + lx.Next() + " ";
            t = lx.Next();
          }
          if (t == "unsigned") t += " " + lx.Next();
          if ((t == "long" || t == "unsigned long") && lx.Peek() == "long") t += " " + lx.Next();
          if (t == "string") {
            if (lx.Peek() == "<") {
              lx.Next();
              m.bound = static_cast<uint32_t>(std::stoul(lx.Next()));
              lx.Expect(">");
            }
          } else {
            while (lx.Peek() == "::") {
              t += lx.Next();
              t += lx.Next();
            }
          }
          m.type = t;
          m.name = lx.Next();
          while (lx.Peek() == "[") {
            lx.Next();
            m.dims.push_back(static_cast<uint32_t>(std::stoul(lx.Next())));
            lx.Expect("]");
          }
          lx.Expect(";");
          if (m.type != "string" && !kPrimitiveSize.count(m.type)) m.type = s.Resolve(m.type, scope);
          d.members.push_back(m);
        }
      }
      lx.Expect(";");
      pending_annotations.clear();
      s.decls_[d.scoped] = d;
      continue;
    }
    if (w == "const" || w == "typedef") lx.Fail("'" + w + "' is not supported by this reader");
    lx.Fail("unexpected '" + w + "'");
  }
  if (!scope.empty()) lx.Fail("missing '}' for module " + scope.back());
  return s;
}

std::string IdlSchema::Resolve(const std::string& type, const std::vector<std::string>& scope) const {
  std::string t = type.rfind("::", 0) == 0 ? type.substr(2) : type;
  for (size_t n = scope.size() + 1; n-- > 0;) {
    std::vector<std::string> prefix(scope.begin(), scope.begin() + static_cast<long>(n));
    const std::string cand = Join(prefix, "::") + (prefix.empty() ? "" : "::") + t;
    if (decls_.count(cand)) return cand;
  }
  throw IdlError("unknown type '" + type + "'");
}

const std::string& IdlSchema::BuiltinText() {
  static const std::string text(kToeholdIdlText);
  return text;
}

const IdlSchema& IdlSchema::Builtin() {
  static const IdlSchema s = Parse(BuiltinText(), "idl/toehold.idl");
  return s;
}

void IdlSchema::Deps(const std::string& scoped, std::vector<std::string>& order,
                     std::map<std::string, bool>& seen) const {
  if (seen[scoped]) return;
  seen[scoped] = true;
  const Decl& d = decls_.at(scoped);
  for (const Member& m : d.members)
    if (decls_.count(m.type)) Deps(m.type, order, seen);
  order.push_back(scoped);
}

std::string IdlSchema::Flattened(const std::string& scoped_name) const {
  if (!Has(scoped_name)) throw IdlError("no type '" + scoped_name + "' in the IDL");
  std::vector<std::string> order;
  std::map<std::string, bool> seen;
  Deps(scoped_name, order, seen);
  std::ostringstream os;
  std::vector<std::string> open;
  for (const std::string& name : order) {
    const Decl& d = decls_.at(name);
    // Close and open modules to reach d's scope.
    size_t common = 0;
    while (common < open.size() && common < d.modules.size() && open[common] == d.modules[common]) ++common;
    while (open.size() > common) {
      open.pop_back();
      os << std::string(2 * open.size(), ' ') << "};\n";
    }
    while (open.size() < d.modules.size()) {
      os << std::string(2 * open.size(), ' ') << "module " << d.modules[open.size()] << " {\n";
      open.push_back(d.modules[open.size()]);
    }
    const std::string ind(2 * open.size(), ' ');
    if (d.kind == Decl::kEnum) {
      os << ind << "enum " << d.name << " {\n";
      for (size_t i = 0; i < d.enumerators.size(); ++i)
        os << ind << "  " << d.enumerators[i] << (i + 1 < d.enumerators.size() ? ",\n" : "\n");
      os << ind << "};\n";
    } else {
      os << ind << "struct " << d.name << " {\n";
      for (const Member& m : d.members) {
        os << ind << "  " << m.annotations;
        if (m.type == "string") {
          os << "string";
          if (m.bound) os << "<" << m.bound << ">";
        } else if (auto dep = decls_.find(m.type); dep != decls_.end()) {
          // Same module: the plain name; elsewhere fully scoped.
          os << (dep->second.modules == d.modules ? dep->second.name : "::" + dep->second.scoped);
        } else {
          os << m.type;
        }
        os << " " << m.name;
        for (uint32_t n : m.dims) os << "[" << n << "]";
        os << ";\n";
      }
      os << ind << "};\n";
    }
  }
  while (!open.empty()) {
    open.pop_back();
    os << std::string(2 * open.size(), ' ') << "};\n";
  }
  return os.str();
}

std::vector<std::string> IdlSchema::Columns(const std::string& scoped_name) const {
  if (!Has(scoped_name)) throw IdlError("no type '" + scoped_name + "' in the IDL");
  std::vector<std::string> cols;
  std::function<void(const std::string&, const std::string&)> walk = [&](const std::string& type,
                                                                         const std::string& prefix) {
    const Decl& d = decls_.at(type);
    for (const Member& m : d.members) {
      std::vector<std::string> names{prefix + m.name};
      for (uint32_t n : m.dims) {
        std::vector<std::string> next;
        for (const auto& base : names)
          for (uint32_t i = 0; i < n; ++i) next.push_back(base + "[" + std::to_string(i) + "]");
        names = next;
      }
      for (const auto& nm : names) {
        if (decls_.count(m.type) && decls_.at(m.type).kind == Decl::kStruct) {
          walk(m.type, nm + ".");
        } else {
          cols.push_back(nm);
        }
      }
    }
  };
  walk(scoped_name, "");
  return cols;
}

std::vector<std::string> IdlSchema::Decode(const std::string& scoped_name, std::string_view cdr,
                                           bool enum_names) const {
  if (!Has(scoped_name)) throw IdlError("no type '" + scoped_name + "' in the IDL");
  if (cdr.size() < 4) throw IdlError("CDR sample shorter than its 4-byte encapsulation header");
  if (cdr[0] != 0 || cdr[1] != 1) throw IdlError("only little-endian plain CDR (encapsulation 0x0001) is supported");
  CdrIn in(cdr.substr(4));
  std::vector<std::string> out;
  std::function<void(const std::string&)> walk = [&](const std::string& type) {
    const Decl& d = decls_.at(type);
    for (const Member& m : d.members) {
      size_t count = 1;
      for (uint32_t n : m.dims) count *= n;
      for (size_t k = 0; k < count; ++k) {
        if (m.type == "string") {
          const uint32_t len = static_cast<uint32_t>(in.Unsigned(4));
          std::string_view sv = in.Bytes(len);
          if (!sv.empty() && sv.back() == '\0') sv.remove_suffix(1);
          std::string q = "\"";
          for (char c : sv) q += c == '"' ? std::string("\"\"") : std::string(1, c);
          out.push_back(q + "\"");
        } else if (auto it = kPrimitiveSize.find(m.type); it != kPrimitiveSize.end()) {
          const uint64_t raw = in.Unsigned(static_cast<size_t>(it->second));
          std::ostringstream os;
          if (m.type == "double") {
            double v;
            std::memcpy(&v, &raw, 8);
            os << std::setprecision(17) << v;
          } else if (m.type == "float") {
            float v;
            const uint32_t r32 = static_cast<uint32_t>(raw);
            std::memcpy(&v, &r32, 4);
            os << std::setprecision(9) << v;
          } else if (m.type == "long" || m.type == "short" || m.type == "long long") {
            const int bits = it->second * 8;
            const int64_t v =
                bits == 64 ? static_cast<int64_t>(raw) : static_cast<int64_t>(raw << (64 - bits)) >> (64 - bits);
            os << v;
          } else {
            os << raw;
          }
          out.push_back(os.str());
        } else if (decls_.at(m.type).kind == Decl::kEnum) {
          const uint32_t v = static_cast<uint32_t>(in.Unsigned(4));
          const auto& e = decls_.at(m.type).enumerators;
          out.push_back(enum_names && v < e.size() ? e[v] : std::to_string(v));
        } else {
          walk(m.type);
        }
      }
    }
  };
  walk(scoped_name);
  return out;
}

}  // namespace toehold::services
