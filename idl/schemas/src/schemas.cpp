#include "vantage/idl/schemas.hpp"

#include <algorithm>
#include <cctype>
#include <map>
#include <set>

#include <fmt/format.h>

#include "embedded.hpp"

namespace vantage::idl {
namespace {

/// What the embedded files declare and include, found once.
struct Catalog {
  std::map<std::string, std::size_t> type_file;      // fully qualified name -> file
  std::vector<std::vector<std::size_t>> includes;   // per file, the files it #includes
};

std::size_t file_index(std::string_view name) {
  const auto& files = detail::embedded_idl();
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (files[i].name == name) return i;
  }
  return files.size();
}

/// The IDL's tokens without comments and preprocessor lines: identifiers, numbers, punctuation.
std::vector<std::string> tokens(std::string_view text) {
  std::vector<std::string> out;
  std::size_t i = 0;
  bool line_start = true;
  while (i < text.size()) {
    const char c = text[i];
    if (c == '\n') {
      line_start = true;
      ++i;
      continue;
    }
    if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
      continue;
    }
    if (line_start && c == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
      continue;
    }
    line_start = false;
    if (text.substr(i, 2) == "//") {
      while (i < text.size() && text[i] != '\n') ++i;
    } else if (text.substr(i, 2) == "/*") {
      const std::size_t end = text.find("*/", i + 2);
      i = end == std::string_view::npos ? text.size() : end + 2;
    } else if (c == '"') {
      std::size_t j = i + 1;
      while (j < text.size() && text[j] != '"') j += text[j] == '\\' ? 2 : 1;
      out.emplace_back(text.substr(i, j + 1 - i));
      i = j + 1;
    } else if (std::isalnum(static_cast<unsigned char>(c)) || c == '_') {
      std::size_t j = i;
      while (j < text.size() && (std::isalnum(static_cast<unsigned char>(text[j])) || text[j] == '_')) ++j;
      out.emplace_back(text.substr(i, j - i));
      i = j;
    } else {
      out.emplace_back(1, c);
      ++i;
    }
  }
  return out;
}

const Catalog& catalog() {
  static const Catalog cat = [] {
    Catalog c;
    const auto& files = detail::embedded_idl();
    c.includes.resize(files.size());
    for (std::size_t f = 0; f < files.size(); ++f) {
      // #include "x.idl" lines name the files this one depends on.
      std::string_view text = files[f].text;
      for (std::size_t pos = 0; (pos = text.find("#include", pos)) != std::string_view::npos;) {
        const std::size_t open = text.find_first_of("\"<", pos);
        const std::size_t close = open == std::string_view::npos ? open : text.find_first_of("\">", open + 1);
        if (close == std::string_view::npos) break;
        const std::size_t dep = file_index(text.substr(open + 1, close - open - 1));
        if (dep < files.size()) c.includes[f].push_back(dep);
        pos = close;
      }
      // Declarations inside module scopes; braces of structs, enums and unions are skipped over.
      const auto t = tokens(text);
      std::vector<std::string> scope;     // module names
      std::vector<bool> brace_is_module;  // one per open brace
      for (std::size_t i = 0; i < t.size(); ++i) {
        if (t[i] == "module" && i + 2 < t.size() && t[i + 2] == "{") {
          scope.push_back(t[i + 1]);
          brace_is_module.push_back(true);
          i += 2;
        } else if (t[i] == "{") {
          brace_is_module.push_back(false);
        } else if (t[i] == "}") {
          if (!brace_is_module.empty()) {
            if (brace_is_module.back() && !scope.empty()) scope.pop_back();
            brace_is_module.pop_back();
          }
        } else if ((t[i] == "struct" || t[i] == "enum" || t[i] == "union") && i + 2 < t.size() &&
                   std::all_of(brace_is_module.begin(), brace_is_module.end(), [](bool m) { return m; }) &&
                   t[i + 2] != ";") {  // a forward declaration defines nothing
          std::string name;
          for (const auto& s : scope) name += s + "::";
          name += t[i + 1];
          c.type_file.emplace(std::move(name), f);
        }
      }
    }
    return c;
  }();
  return cat;
}

void visit(std::size_t f, const Catalog& c, std::set<std::size_t>& seen, std::vector<std::size_t>& order) {
  if (!seen.insert(f).second) return;
  for (std::size_t dep : c.includes[f]) visit(dep, c, seen, order);
  order.push_back(f);  // after everything it includes
}

/// The text without preprocessor lines (#include, include guards): the parser takes plain IDL.
std::string without_preprocessor(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t pos = 0; pos < text.size();) {
    std::size_t end = text.find('\n', pos);
    end = end == std::string_view::npos ? text.size() : end + 1;
    const std::string_view line = text.substr(pos, end - pos);
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string_view::npos || line[first] != '#') out.append(line);
    pos = end;
  }
  return out;
}

}  // namespace

Expected<std::string> find_schema_idl(std::string_view type_name) {
  const Catalog& c = catalog();
  auto it = c.type_file.find(std::string(type_name));
  if (it == c.type_file.end()) {
    return fail(ErrorCode::kNotFound, fmt::format("no IDL file in idl/ defines the type '{}' (a fully qualified name, "
                                                  "e.g. vantage::msg::RangeImage)",
                                                  type_name));
  }
  std::set<std::size_t> seen;
  std::vector<std::size_t> order;
  visit(it->second, c, seen, order);
  const auto& files = detail::embedded_idl();
  std::string out;
  for (std::size_t f : order) {
    if (!out.empty()) out += "\n";
    out += fmt::format("// ---- {} ----\n", files[f].name);
    out += without_preprocessor(files[f].text);
  }
  return out;
}

std::string schema_idl(std::string_view type_name) {
  auto text = find_schema_idl(type_name);
  return text ? std::move(*text) : std::string();
}

std::vector<std::string> type_names() {
  std::vector<std::string> out;
  for (const auto& [name, file] : catalog().type_file) out.push_back(name);
  return out;
}

std::vector<IdlFile> idl_files() {
  std::vector<IdlFile> out;
  for (const auto& f : detail::embedded_idl()) out.push_back({f.name, f.text});
  return out;
}

}  // namespace vantage::idl
