#pragma once
// Typed TOML reading with "file:line: key: what was expected" errors, shared
// by every loader a user hands a file to (scenarios, parameter files, device
// descriptions, measured data).
#include "dem/MaterialTable.hpp"
#include "dem/Types.hpp"

#include <toml++/toml.h>

#include <cmath>
#include <functional>
#include <initializer_list>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace seeddem::metering::io {

using dem::InputError;
using dem::Vec3;

/// Reads typed values from a toml table and reports errors with file, line,
/// full key path and what was expected.
class TomlReader {
 public:
  explicit TomlReader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const toml::node* n, const std::string& key, const std::string& what) const {
    std::ostringstream s;
    s << file_;
    if (n && n->source().begin.line > 0) s << ":" << n->source().begin.line;
    s << ": " << key << ": " << what;
    throw InputError(s.str());
  }
  std::string where(const toml::node& n) const {
    return file_ + ":" + std::to_string(n.source().begin.line);
  }

  /// Rejects keys not in `allowed` (catches typos such as "desnity").
  void checkKeys(const toml::table& t, const std::string& path, std::initializer_list<std::string_view> allowed) const {
    for (const auto& [k, v] : t) {
      bool ok = false;
      for (auto a : allowed) ok = ok || (k.str() == a);
      if (!ok) {
        std::string list;
        for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        fail(&v, path + key(path, k.str()), "unknown key (allowed here: " + list + ")");
      }
    }
  }

  /// The suffix to append to `path` for key `k` ("k" at the root, ".k" below it).
  static std::string key(const std::string& path, std::string_view k) {
    std::string s;
    if (!path.empty()) s.push_back('.');
    s.append(k);
    return s;
  }

  double number(const toml::table& t, const std::string& path, std::string_view k, std::optional<double> def,
                const std::function<bool(double)>& ok, const char* expected) const {
    const toml::node* n = t.get(k);
    const std::string full = path + key(path, k);
    if (!n) {
      if (def) return *def;
      fail(&t, full, std::string("missing key; expected ") + expected);
    }
    std::optional<double> v;
    if (auto f = n->as_floating_point()) v = f->get();
    else if (auto i = n->as_integer()) v = static_cast<double>(i->get());
    if (!v) fail(n, full, std::string("expected a number (") + expected + ")");
    if (!std::isfinite(*v) || !ok(*v)) {
      std::ostringstream s;
      s << "expected " << expected << ", got " << *v;
      fail(n, full, s.str());
    }
    return *v;
  }

  std::string string(const toml::table& t, const std::string& path, std::string_view k,
                     std::optional<std::string> def) const {
    const toml::node* n = t.get(k);
    const std::string full = path + key(path, k);
    if (!n) {
      if (def) return *def;
      fail(&t, full, "missing key; expected a string");
    }
    if (auto s = n->as_string()) return s->get();
    fail(n, full, "expected a string");
  }

  bool boolean(const toml::table& t, const std::string& path, std::string_view k, bool def) const {
    const toml::node* n = t.get(k);
    if (!n) return def;
    if (auto b = n->as_boolean()) return b->get();
    fail(n, path + key(path, k), "expected true or false");
  }

  std::vector<double> numbers(const toml::node& n, const std::string& full, size_t count) const {
    const toml::array* a = n.as_array();
    if (!a || (count > 0 && a->size() != count))
      fail(&n, full, "expected an array of " + std::to_string(count) + " numbers");
    std::vector<double> out;
    for (const auto& e : *a) {
      std::optional<double> v;
      if (auto f = e.as_floating_point()) v = f->get();
      else if (auto i = e.as_integer()) v = static_cast<double>(i->get());
      if (!v || !std::isfinite(*v)) fail(&n, full, "expected finite numbers");
      out.push_back(*v);
    }
    return out;
  }

  Vec3 vec3(const toml::table& t, const std::string& path, std::string_view k, std::optional<Vec3> def) const {
    const toml::node* n = t.get(k);
    const std::string full = path + key(path, k);
    if (!n) {
      if (def) return *def;
      fail(&t, full, "missing key; expected [x, y, z]");
    }
    auto v = numbers(*n, full, 3);
    return {v[0], v[1], v[2]};
  }

  int material(const toml::table& t, const std::string& path, const dem::MaterialTable& m) const {
    const std::string name = string(t, path, "material", std::nullopt);
    if (auto i = m.find(name)) return *i;
    std::string known;
    for (int i = 0; i < m.size(); ++i) known += (known.empty() ? "" : ", ") + m.material(i).name;
    fail(t.get("material"), path + ".material",
         "unknown material '" + name + "' (defined in [materials]: " + (known.empty() ? "none" : known) + ")");
  }

  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

inline const auto positive = [](double v) { return v > 0.0; };
inline const auto nonnegative = [](double v) { return v >= 0.0; };

inline const toml::table& tableAt(const TomlReader& r, const toml::node& n, const std::string& path) {
  if (auto t = n.as_table()) return *t;
  r.fail(&n, path, "expected a table");
}

inline const toml::array* arrayOfTables(const TomlReader& r, const toml::table& root, std::string_view k) {
  const toml::node* n = root.get(k);
  if (!n) return nullptr;
  const toml::array* a = n->as_array();
  if (!a || !a->is_array_of_tables()) r.fail(n, std::string(k), "expected [[" + std::string(k) + "]] entries");
  return a;
}

inline toml::table parseToml(const std::string& text, const std::string& name) {
  try {
    return toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << name << ":" << e.source().begin.line << ":" << e.source().begin.column << ": TOML syntax error: " << e.description();
    throw InputError(s.str());
  }
}


}  // namespace seeddem::metering::io
