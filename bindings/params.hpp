// Copyright emonav contributors. SPDX-License-Identifier: Apache-2.0
#pragma once
// A Params struct as a Python class made from its parameter table (emonav/params.hpp): keyword
// construction checked field by field and then as a whole (the struct's validate), read-only
// fields with their docs, replace(), to_dict(), fields(), equality, repr, copy and pickling.
// Python's emonav.*Params are these classes: the fields are written once, in C++.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/typing.h>

#include <cmath>
#include <functional>
#include <limits>
#include <list>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "emonav/error.hpp"
#include "emonav/params.hpp"

namespace emonav::bindings {

namespace py = pybind11;

/// A field that is not a scalar (a nested Params struct, an enum, a matrix), bound by hand.
template <class P>
struct ParamExtra {
  const char* name;
  const char* doc;
  std::function<py::object(const P&)> get;
  std::function<void(P&, py::handle)> set;
};

namespace detail {

inline std::string repr_of(py::handle h) { return py::repr(h).cast<std::string>(); }

inline bool is_bool(py::handle h) {
  return py::isinstance<py::bool_>(h) ||
         std::string(py::str(py::type::of(h).attr("__name__"))) == "bool_";
}

// A Python number as T, or ValueError naming the field.
template <class T>
T scalar(py::handle h, const std::string& what) {
  if constexpr (std::is_same_v<T, bool>) {
    EMONAV_CHECK(is_bool(h), what << " must be True or False, got " << repr_of(h));
    return h.cast<bool>();
  } else {
    double v = 0;
    bool ok = !is_bool(h);
    if (ok) {
      try {
        v = py::float_(py::reinterpret_borrow<py::object>(h)).cast<double>();
      } catch (const py::error_already_set&) {
        ok = false;
      }
    }
    if constexpr (std::is_integral_v<T>) {
      // Whole and within T's range (a cast of 1e30 to int is undefined).
      EMONAV_CHECK(ok && std::isfinite(v) && v == std::floor(v) &&
                       v >= static_cast<double>(std::numeric_limits<T>::min()) &&
                       v <= static_cast<double>(std::numeric_limits<T>::max()),
                   what << " must be " << (std::is_signed_v<T> ? "an integer" : "an integer >= 0")
                        << ", got " << repr_of(h));
      return static_cast<T>(v);
    } else {
      EMONAV_CHECK(ok, what << " must be a number, got " << repr_of(h));
      return v;
    }
  }
}

template <class P>
std::string known_fields(const std::vector<ParamExtra<P>>& extras) {
  std::string known;
  for (const ParamField<P>& f : param_table<P>())
    known += (known.empty() ? "" : ", ") + std::string(f.name);
  for (const ParamExtra<P>& e : extras) known += ", " + std::string(e.name);
  return known;
}

template <class P>
void apply(P& p, const py::dict& changes, const std::string& cls,
           const std::vector<ParamExtra<P>>& extras) {
  for (const auto& [key, value] : changes) {
    const std::string name = py::str(key);
    bool done = false;
    for (const ParamField<P>& f : param_table<P>())
      if (name == f.name) {
        std::visit(
            [&](auto member) {
              using T = std::remove_reference_t<decltype(p.*member)>;
              p.*member = scalar<T>(value, cls + " " + name);
            },
            f.member);
        done = true;
      }
    for (const ParamExtra<P>& e : extras)
      if (name == e.name) {
        e.set(p, value);
        done = true;
      }
    EMONAV_CHECK(
        done, cls << ": unknown field '" << name << "'; known fields are " << known_fields(extras));
  }
}

using FieldDict = py::typing::Dict<py::str, py::object>;

template <class P>
FieldDict to_dict(const P& p, const std::vector<ParamExtra<P>>& extras) {
  FieldDict d;
  for (const ParamField<P>& f : param_table<P>())
    std::visit([&](auto member) { d[f.name] = py::cast(p.*member); }, f.member);
  for (const ParamExtra<P>& e : extras) d[e.name] = e.get(p);
  return d;
}

// `text` in lines of at most `width` characters, continuation lines indented by `indent`.
inline std::string wrap(const std::string& text, const std::string& indent, std::size_t width) {
  std::istringstream words(text);
  std::string word, out, line;
  while (words >> word) {
    if (!line.empty() && line.size() + 1 + word.size() > width) {
      out += line + "\n" + indent;
      line.clear();
    }
    line += (line.empty() ? "" : " ") + word;
  }
  return out + line;
}

// A docstring that lives as long as the module (pybind11 keeps the pointer).
inline const char* kept(std::string text) {
  static std::list<std::string> store;
  return store.emplace_back(std::move(text)).c_str();
}

template <class T>
const char* type_name() {
  if constexpr (std::is_same_v<T, bool>) return "bool";
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) return "int";
  return "float";
}

template <class P>
std::string docstring(const std::string& summary, const std::vector<ParamExtra<P>>& extras) {
  std::ostringstream os;
  const P defaults{};
  os << summary << "\n\nFields (keyword arguments; read-only, change them with replace()):\n";
  for (const ParamField<P>& f : param_table<P>())
    std::visit(
        [&](auto member) {
          using T = std::decay_t<decltype(defaults.*member)>;
          os << "\n"
             << f.name << " : " << type_name<T>() << " = "
             << detail::repr_of(py::cast(defaults.*member)) << "\n    " << wrap(f.doc, "    ", 76);
        },
        f.member);
  for (const ParamExtra<P>& e : extras) os << "\n" << e.name << "\n    " << wrap(e.doc, "    ", 76);
  return os.str();
}

}  // namespace detail

namespace detail {

// A P from keyword changes over `base`, checked field by field and then as a whole.
template <class P>
P changed(const P& base, const py::dict& changes, const std::string& cls, void (*check)(const P&),
          const std::vector<ParamExtra<P>>& extras) {
  P p = base;
  apply(p, changes, cls, extras);
  check(p);
  return p;
}

// The constructor, replace(), to_dict() and fields().
template <class P>
void def_value_methods(py::class_<P>& c, const std::string& cls, void (*check)(const P&),
                       const std::vector<ParamExtra<P>>& extras) {
  c.def(py::init([cls, check, extras](const py::KWArgs<py::object>& kw) {
     return changed(P{}, kw, cls, check, extras);
   }))
      .def(
          "replace",
          [cls, check, extras](const P& self, const py::KWArgs<py::object>& kw) {
            return changed(self, kw, cls, check, extras);
          },
          "A copy with the given fields changed (checked like the constructor).")
      .def(
          "to_dict", [extras](const P& p) { return to_dict(p, extras); },
          "{field: value} in the table's order.")
      .def_static(
          "fields",
          [extras]() {
            py::typing::List<py::typing::Tuple<py::str, py::str, py::object, py::str>> out;
            const P defaults{};
            for (const ParamField<P>& f : param_table<P>())
              std::visit(
                  [&](auto member) {
                    using T = std::decay_t<decltype(defaults.*member)>;
                    out.append(py::make_tuple(f.name, type_name<T>(), defaults.*member, f.doc));
                  },
                  f.member);
            for (const ParamExtra<P>& e : extras)
              out.append(py::make_tuple(e.name, "object", e.get(defaults), e.doc));
            return out;
          },
          "[(name, type, default, doc)]: the scalar fields ('float', 'int', 'bool'),\n"
          "then the others ('object').");
}

// Equality and hashing by value, repr, copy and pickling.
template <class P>
void def_object_protocol(py::class_<P>& c, const std::string& cls, void (*check)(const P&),
                         const std::vector<ParamExtra<P>>& extras) {
  c.def("__eq__",
        [extras](const P& a, const py::object& b) {
          if (!py::isinstance<P>(b)) return false;
          return to_dict(a, extras).equal(to_dict(b.cast<const P&>(), extras));
        })
      .def("__repr__",
           [cls, extras](const P& p) {
             std::string s = cls + "(";
             bool first = true;
             for (const auto& [k, v] : to_dict(p, extras)) {
               s += (first ? "" : ", ") + std::string(py::str(k)) + "=" + repr_of(v);
               first = false;
             }
             return s + ")";
           })
      .def("__hash__",
           [](const P& p) {
             return py::hash(py::str(py::repr(py::cast(p))));  // frozen: hashable by value
           })
      .def("__copy__", [](const P& p) { return P(p); })
      .def("__deepcopy__", [](const P& p, const py::object&) { return P(p); })
      .def(py::pickle([extras](const P& p) { return to_dict(p, extras); },
                      [cls, check, extras](const FieldDict& d) {
                        return changed(P{}, d, cls, check, extras);
                      }));
}

// Every field as a read-only property with its doc.
template <class P>
void def_field_properties(py::class_<P>& c, const std::vector<ParamExtra<P>>& extras) {
  for (const ParamField<P>& f : param_table<P>())
    std::visit(
        [&](auto member) {
          c.def_property_readonly(
              f.name, [member](const P& p) { return p.*member; }, kept(wrap(f.doc, "", 80)));
        },
        f.member);
  for (const ParamExtra<P>& e : extras)
    c.def_property_readonly(e.name, e.get, kept(wrap(e.doc, "", 80)));
}

}  // namespace detail

/// Binds P as `name`: see the file's comment. `check` validates a whole struct (throws
/// invalid_argument, which Python sees as ValueError).
template <class P>
py::class_<P> bind_params(py::module_& m, const char* name, const std::string& summary,
                          void (*check)(const P&), std::vector<ParamExtra<P>> extras = {}) {
  py::class_<P> c(m, name);
  c.doc() = detail::docstring<P>(summary, extras);
  detail::def_value_methods(c, name, check, extras);
  detail::def_object_protocol(c, name, check, extras);
  detail::def_field_properties(c, extras);
  return c;
}

}  // namespace emonav::bindings
