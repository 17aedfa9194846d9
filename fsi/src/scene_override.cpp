// --set overrides: one key of raw scene JSON, named by its path through the table.
#include "scene_internal.hpp"

#include <cstdio>

namespace fsi {

using namespace scene_detail;

namespace {

struct Token {
  std::string key;
  long index = -1;  // >= 0: an [index]
};

// "a.b[2].c" -> a, b, [2], c
std::vector<Token> tokens_of(const std::string& path, const std::string& where) {
  std::vector<Token> tokens;
  for (std::size_t i = 0; i < path.size();) {
    if (path[i] == '.') {
      ++i;
      continue;
    }
    if (path[i] == '[') {
      const std::size_t close = path.find(']', i);
      const std::string n = close == std::string::npos ? "" : path.substr(i + 1, close - i - 1);
      if (n.empty() || n.find_first_not_of("0123456789") != std::string::npos)
        throw InputError(where + ": the index in " + path + " must be a number in [...], got \"" +
                         path.substr(i) + "\"");
      // An index is at most 9 digits here: no scene has a billion bodies, and std::stol of 20
      // digits would throw.
      if (n.size() > 9)
        throw InputError(where + ": the index in " + path + " must be below 1000000000, got " + n);
      tokens.push_back({"", std::stol(n)});
      i = close + 1;
      continue;
    }
    const std::size_t end = path.find_first_of(".[", i);
    tokens.push_back({path.substr(i, end - i)});
    i = end == std::string::npos ? path.size() : end;
  }
  return tokens;
}

// The table's errors, prefixed with the --set that caused them.
template <class F>
void as_set(const std::string& where, F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
}

// A value for one key is checked now, so that the error names the --set. What depends on the
// entry's variant waits for the reader, as a later --set may change the variant: a key of
// another variant (the reader says it does not apply), a variant's own range (a capsule's
// half_height).
void check_set_value(const std::string& where, const ObjectSpec& spec, const Json& entry, const KeySpec& k,
                     const Json& v, const std::string& at) {
  if (v.is_null()) return;
  if (!spec.selector.empty()) {
    const Json* variant = entry.contains(spec.selector) ? &entry[spec.selector] : &spec.find(spec.selector)->default_value;
    if (variant->is_string() && !k.applies_to(variant->get<std::string>())) return;
  }
  as_set(where, [&] { check_value(k, &v, at, ""); });
}

// The offset of the first byte that is not part of well-formed UTF-8 (RFC 3629: no overlong
// forms, no surrogates, nothing above U+10FFFF), or npos. A scene file's text is checked by
// the JSON parser; a --set value that is not JSON is taken as it comes, so it is checked here.
std::size_t first_invalid_utf8(const std::string& s) {
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(s[i]); };
  for (std::size_t i = 0; i < s.size();) {
    const unsigned char c = byte(i);
    std::size_t n = 0;
    unsigned char lo = 0x80, hi = 0xBF;  // the range of the second byte
    if (c < 0x80) n = 0;
    else if (c >= 0xC2 && c <= 0xDF) n = 1;
    else if (c == 0xE0) n = 2, lo = 0xA0;
    else if (c >= 0xE1 && c <= 0xEC) n = 2;
    else if (c == 0xED) n = 2, hi = 0x9F;
    else if (c >= 0xEE && c <= 0xEF) n = 2;
    else if (c == 0xF0) n = 3, lo = 0x90;
    else if (c >= 0xF1 && c <= 0xF3) n = 3;
    else if (c == 0xF4) n = 3, hi = 0x8F;
    else return i;
    if (n > 0 && i + n >= s.size()) return i;  // cut short
    for (std::size_t k = 1; k <= n; ++k) {
      const unsigned char b = byte(i + k);
      if (k == 1 ? (b < lo || b > hi) : (b < 0x80 || b > 0xBF)) return i;
    }
    i += n + 1;
  }
  return std::string::npos;
}

}  // namespace

void apply_override(Json& scene, const std::string& assignment) {
  if (const std::size_t bad = first_invalid_utf8(assignment); bad != std::string::npos) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02X", static_cast<unsigned char>(assignment[bad]));
    throw InputError("--set " + assignment.substr(0, bad) + "...: must be UTF-8 text, got the byte " + hex +
                     " at offset " + std::to_string(bad));
  }
  const std::string where = "--set " + assignment;
  const std::size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(where + ": must be key.path=value, got no '='");
  const std::string path = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  Json value;
  try {
    value = Json::parse(text);
  } catch (const Json::out_of_range& e) {
    throw InputError(where + ": " + number_overflow_message(assignment.substr(0, eq), e.what()));
  } catch (const Json::parse_error&) {
    value = text;  // not JSON: a string
  }
  const std::vector<Token> tokens = tokens_of(path, where);
  if (tokens.empty() || tokens[0].index >= 0) throw InputError(where + ": must start with a key, got \"" + path + "\"");
  if (!scene.is_object()) throw InputError(where + ": the scene must be an object");
  const ObjectSpec* spec = &object_spec("scene");
  Json* node = &scene;
  std::string at;  // the path so far
  for (std::size_t t = 0; t < tokens.size(); ++t) {
    const Token& tok = tokens[t];
    if (tok.index >= 0) throw InputError(where + ": " + at + " is not an array, got an index");
    const KeySpec* k = spec->find(tok.key);
    if (!k) as_set(where, [&] { unknown_key(at, tok.key, *spec); });
    at = child_path(at, tok.key);
    const bool last = t + 1 == tokens.size();
    if (k->type == Type::Object && !last) {
      Json& child = (*node)[tok.key];
      if (child.is_null()) child = Json::object();
      if (!child.is_object()) throw InputError(where + ": " + at + " must be an object, got " + child.dump());
      node = &child;
      spec = &object_spec(k->object);
      continue;
    }
    if (k->type == Type::Array && !last) {
      const Token& idx = tokens[++t];
      if (idx.index < 0) throw InputError(where + ": " + at + " is an array: give an index, " + at + "[i]");
      const auto arr = node->find(tok.key);  // (not operator[]: a refused path adds no key)
      const std::size_t n = arr != node->end() && arr->is_array() ? arr->size() : 0;
      if (static_cast<std::size_t>(idx.index) >= n)
        throw InputError(where + ": " + at + " has " + std::to_string(n) + " entries, got index " +
                         std::to_string(idx.index));
      at.append("[").append(std::to_string(idx.index)).append("]");  // (GCC 12 -Wrestrict false positive on "[" + s)
      node = &(*arr)[idx.index];
      spec = &object_spec(k->object);
      // An entry is an object (its keys are read with the rest of the scene); found by fuzz_set:
      // a string put there, then one of its keys set, made nlohmann throw type_error.
      const Json& entry = t + 1 == tokens.size() ? value : *node;
      if (!entry.is_object())
        throw InputError(where + ": " + at + " must be an object, got " + show(&entry));
      if (t + 1 == tokens.size()) {
        *node = value;  // the whole entry, read with the rest of the scene
        return;
      }
      continue;
    }
    if (last) {
      check_set_value(where, *spec, *node, *k, value, at);
      (*node)[tok.key] = value;
      return;
    }
    // A component of a vector: key[i] as the last token.
    const Token& idx = tokens[t + 1];
    const std::size_t size = k->type == Type::Vector || k->type == Type::Bool3 ? 3 : k->type == Type::Quaternion ? 4 : 0;
    if (idx.index < 0 || size == 0 || t + 2 != tokens.size())
      throw InputError(where + ": " + at + " is a " + type_name(k->type) + ", it has no key \"" + idx.key + "\"");
    if (static_cast<std::size_t>(idx.index) >= size)
      throw InputError(where + ": " + at + " has " + std::to_string(size) + " components, got index " +
                       std::to_string(idx.index));
    const auto current = node->find(tok.key);
    Json v = current != node->end() ? *current : Json();
    if (v.is_null()) v = k->default_value;
    if (!v.is_array() || v.size() != size)
      throw InputError(where + ": " + at + " has no value to change a component of (give all of it)");
    v[idx.index] = value;
    check_set_value(where, *spec, *node, *k, v, at);
    (*node)[tok.key] = v;
    return;
  }
}

}  // namespace fsi
