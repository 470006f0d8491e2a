// The .nefem.h5 file on the HDF5 C API. Layout: docs/FORMAT.md. The only HDF5 user in nefem.
#include "mesh/io/nefem_file.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <type_traits>
#include <utility>

#include "mesh/cad/model.hpp"

namespace nefem::io {
namespace {

static_assert(sizeof(Vec3) == 3 * sizeof(double) && sizeof(Vec2) == 2 * sizeof(double));
static_assert(static_cast<int>(volume::TetKind::Straight) == 0 &&
              static_cast<int>(volume::TetKind::FaceCone) == 1 &&
              static_cast<int>(volume::TetKind::Split) == 2);
static_assert(static_cast<int>(surface::NodeOn::Volume) == 0 &&
              static_cast<int>(surface::NodeOn::Vertex) == 3);
static_assert(static_cast<int>(surface::SideKind::StraightUV) == 0 &&
              static_cast<int>(surface::SideKind::CubicUV) == 1 &&
              static_cast<int>(surface::SideKind::CadEdge) == 2);

constexpr const char* kHashAlgorithm = "fnv1a-64";
constexpr const char* kDamaged =
    "; the file is damaged or was not written by nefem: re-create it with `nefem mesh`";

std::string S(long long v) {
  return std::to_string(v);
}

// ---------------------------------------------------------------------------------------------
// Validation of the in-memory content, naming each value by its dataset in the file.
class Checker {
 public:
  Checker(const std::string& where, ErrorKind kind) : where_(where), kind_(kind) {}
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(kind_, where_ + ": " + what +
                           (kind_ == ErrorKind::BadInput
                                ? kDamaged
                                : "; nothing was written (a bug in its producer)"));
  }
  void id(const std::string& ds, long long v, long long n, const char* what) const {
    if (v < 0 || v >= n)
      fail(ds + " = " + S(v) + " is not a " + what + " id (there are " + S(n) + ")");
  }
  void id_or_none(const std::string& ds, long long v, long long n, const char* what) const {
    if (v != -1) id(ds, v, n, what);
  }
  void code(const std::string& ds, long long v, long long n, const char* what) const {
    if (v < 0 || v >= n)
      fail(ds + " = " + S(v) + " is not a valid " + what + " code (0.." + S(n - 1) + ")");
  }
  void finite(const std::string& ds, double v) const {
    if (!std::isfinite(v)) fail(ds + " is not finite");
  }
  template <class V>
  void finite(const std::string& ds, const V& v) const {
    for (int k = 0; k < v.size(); ++k) finite(ds + "[" + S(k) + "]", v[k]);
  }
  void text(const std::string& ds, const std::string& s) const {
    if (s.find('\0') != std::string::npos) fail(ds + " contains a NUL character");
  }
  void offsets(const std::string& ds, const std::vector<std::int64_t>& o, size_t entities,
               size_t points) const {
    if (o.size() != entities + 1)
      fail(ds + " has " + S(o.size()) + " offsets, expected " + S(entities + 1) +
           " (one per entity plus one)");
    if (o.front() != 0) fail(ds + "[0] = " + S(o.front()) + ", expected 0");
    for (size_t i = 0; i + 1 < o.size(); ++i)
      if (o[i + 1] < o[i]) fail(ds + "[" + S(i + 1) + "] = " + S(o[i + 1]) + " decreases");
    if (o.back() != static_cast<std::int64_t>(points))
      fail(ds + " ends at " + S(o.back()) + " but there are " + S(points) + " points");
  }

 private:
  std::string where_;
  ErrorKind kind_;
};

std::string at(const std::string& ds, size_t i) {
  return ds + "[" + S(i) + "]";
}
std::string at(const std::string& ds, size_t i, size_t k) {
  return at(ds, i) + "[" + S(k) + "]";
}

void validate_rules(const Checker& c, const NefemFile& f) {
  int prev = 0;
  for (const PrecomputedRules& r : f.rules) {
    if (r.order <= prev)
      c.fail("/rules/orders: order " + S(r.order) + " must be >= 1 and larger than the previous (" +
             S(prev) + ")");
    prev = r.order;
    const std::string g = "/rules/order_" + S(r.order) + "/";
    c.offsets(g + "element_offsets", r.element_offsets, f.mesh.tets.size(),
              r.element_points.size());
    if (r.element_weights.size() != r.element_points.size())
      c.fail(g + "element_weights has " + S(r.element_weights.size()) + " entries, expected " +
             S(r.element_points.size()));
    c.offsets(g + "face_offsets", r.face_offsets, f.mesh.boundary.faces.size(),
              r.face_points.size());
    if (r.face_weights.size() != r.face_points.size() ||
        r.face_normals.size() != r.face_points.size())
      c.fail(g + "face_weights/face_normals do not have one entry per face point (" +
             S(r.face_points.size()) + ")");
    for (size_t i = 0; i < r.element_points.size(); ++i) {
      c.finite(at(g + "element_points", i), r.element_points[i]);
      c.finite(at(g + "element_weights", i), r.element_weights[i]);
    }
    for (size_t i = 0; i < r.face_points.size(); ++i) {
      c.finite(at(g + "face_points", i), r.face_points[i]);
      c.finite(at(g + "face_weights", i), r.face_weights[i]);
      c.finite(at(g + "face_normals", i), r.face_normals[i]);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// HDF5 plumbing.
class Hid {
 public:
  Hid() = default;
  Hid(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Hid(Hid&& o) noexcept : id_(std::exchange(o.id_, -1)), close_(o.close_) {}
  Hid& operator=(Hid&& o) noexcept {
    std::swap(id_, o.id_);
    std::swap(close_, o.close_);
    return *this;
  }
  ~Hid() {
    if (id_ >= 0) close_(id_);
  }
  operator hid_t() const { return id_; }
  bool ok() const { return id_ >= 0; }
  /// Closes now; returns the close call's status (closing a file flushes it).
  herr_t close() { return id_ < 0 ? 0 : close_(std::exchange(id_, -1)); }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

template <class T>
struct Types;
template <>
struct Types<std::int8_t> {
  static hid_t mem() { return H5T_NATIVE_INT8; }
  static hid_t file() { return H5T_STD_I8LE; }
};
template <>
struct Types<int> {
  static_assert(sizeof(int) == 4);
  static hid_t mem() { return H5T_NATIVE_INT; }
  static hid_t file() { return H5T_STD_I32LE; }
};
template <>
struct Types<std::int64_t> {
  static hid_t mem() { return H5T_NATIVE_INT64; }
  static hid_t file() { return H5T_STD_I64LE; }
};
template <>
struct Types<double> {
  static hid_t mem() { return H5T_NATIVE_DOUBLE; }
  static hid_t file() { return H5T_IEEE_F64LE; }
};

Hid string_type(size_t size) {
  Hid t(H5Tcopy(H5T_C_S1), H5Tclose);
  if (t.ok() && (H5Tset_size(t, size) < 0 || H5Tset_strpad(t, H5T_STR_NULLTERM) < 0)) return {};
  return t;
}

/// Builds one object at a time in the in-memory file; a failure (HDF5 out of memory) throws
/// Error(Internal) naming the file and the object.
class Writer {
 public:
  explicit Writer(const std::string& where) : where_(where) {
    ocpl_ = Hid(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
    dcpl_ = Hid(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    check(ocpl_.ok() && dcpl_.ok() && H5Pset_obj_track_times(ocpl_, false) >= 0 &&
              H5Pset_obj_track_times(dcpl_, false) >= 0,
          "property lists");
  }
  void check(bool ok, const std::string& what) const {
    if (!ok)
      throw Error(ErrorKind::Internal, where_ + ": HDF5 cannot build " + what +
                                           " in memory (out of memory?); nothing written");
  }
  Hid group(hid_t parent, const char* name) {
    Hid g(H5Gcreate2(parent, name, H5P_DEFAULT, ocpl_, H5P_DEFAULT), H5Gclose);
    check(g.ok(), std::string("group ") + name);
    return g;
  }
  template <class T>
  void dataset(hid_t parent, const char* name, const std::vector<T>& data,
               std::initializer_list<size_t> dims) {
    std::vector<hsize_t> d(dims.begin(), dims.end());
    size_t n = 1;
    for (hsize_t x : d) n *= x;
    check(n == data.size(), std::string("dataset ") + name + " (size mismatch)");
    Hid space(H5Screate_simple(static_cast<int>(d.size()), d.data(), nullptr), H5Sclose);
    check(space.ok(), std::string("dataspace of ") + name);
    Hid ds(H5Dcreate2(parent, name, Types<T>::file(), space, H5P_DEFAULT, dcpl_, H5P_DEFAULT),
           H5Dclose);
    check(ds.ok(), std::string("dataset ") + name);
    if (n > 0)
      check(H5Dwrite(ds, Types<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) >= 0, name);
  }
  void text(hid_t parent, const char* name, const std::string& s) {
    Hid type = string_type(s.size() + 1);
    Hid space(H5Screate(H5S_SCALAR), H5Sclose);
    check(type.ok() && space.ok(), std::string("string type of ") + name);
    Hid ds(H5Dcreate2(parent, name, type, space, H5P_DEFAULT, dcpl_, H5P_DEFAULT), H5Dclose);
    check(ds.ok() && H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.c_str()) >= 0,
          std::string("dataset ") + name);
  }
  template <class T>
  void attr(hid_t obj, const char* name, T v) {
    Hid space(H5Screate(H5S_SCALAR), H5Sclose);
    Hid a(H5Acreate2(obj, name, Types<T>::file(), space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    check(a.ok() && H5Awrite(a, Types<T>::mem(), &v) >= 0, std::string("attribute ") + name);
  }
  void attr(hid_t obj, const char* name, const std::string& s) {
    Hid type = string_type(s.size() + 1);
    Hid space(H5Screate(H5S_SCALAR), H5Sclose);
    check(type.ok() && space.ok(), std::string("string type of ") + name);
    Hid a(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    check(a.ok() && H5Awrite(a, type, s.c_str()) >= 0, std::string("attribute ") + name);
  }

 private:
  std::string where_;
  Hid ocpl_, dcpl_;
};

std::vector<double> flat(const std::vector<Vec3>& v) {
  std::vector<double> out;
  out.reserve(3 * v.size());
  for (const Vec3& x : v) out.insert(out.end(), {x[0], x[1], x[2]});
  return out;
}

void write_content(const NefemFile& f, hid_t file, Writer& w) {
  const surface::BoundaryMesh& b = f.mesh.boundary;
  const size_t N = b.nodes.size(), T = f.mesh.tets.size(), F = b.faces.size(), E = b.edges.size();

  w.attr(file, "format", std::string("nefem"));
  w.attr(file, "version", kFormatVersion);

  {
    Hid g = w.group(file, "mesh");
    w.dataset(g, "nodes", flat(b.nodes), {N, 3});
    std::vector<int> tets;
    tets.reserve(4 * T);
    for (const auto& t : f.mesh.tets) tets.insert(tets.end(), t.begin(), t.end());
    w.dataset(g, "tets", tets, {T, 4});
    w.dataset(g, "tet_kinds", f.tet_kinds, {T});
    Hid c = w.group(g, "node_class");
    std::vector<std::int8_t> on;
    std::vector<int> entity;
    std::vector<double> t, uv;
    for (const surface::NodeClass& k : b.classes) {
      on.push_back(static_cast<std::int8_t>(k.on));
      entity.push_back(k.entity);
      t.push_back(k.t);
      uv.insert(uv.end(), {k.uv[0], k.uv[1]});
    }
    w.dataset(c, "on", on, {N});
    w.dataset(c, "entity", entity, {N});
    w.dataset(c, "t", t, {N});
    w.dataset(c, "uv", uv, {N, 2});
  }
  {
    Hid g = w.group(file, "boundary");
    std::vector<int> faces;
    std::vector<std::int64_t> offsets{0};
    std::vector<int> cface, sedge, suse;
    std::vector<std::int8_t> skind;
    std::vector<double> cuv, st, scubic;
    for (const surface::BoundaryFace& bf : b.faces) {
      faces.insert(faces.end(), bf.nodes.begin(), bf.nodes.end());
      for (const surface::CellSpec& cell : bf.cells) {
        cface.push_back(cell.face);
        for (const Vec2& p : cell.uv) cuv.insert(cuv.end(), {p[0], p[1]});
        for (const surface::CellSideSpec& s : cell.sides) {
          skind.push_back(static_cast<std::int8_t>(s.kind));
          sedge.push_back(s.edge);
          suse.push_back(s.use);
          st.insert(st.end(), {s.t0, s.t1});
          for (const Vec2& p : s.cubic) scubic.insert(scubic.end(), {p[0], p[1]});
        }
      }
      offsets.push_back(static_cast<std::int64_t>(cface.size()));
    }
    const size_t C = cface.size();
    w.dataset(g, "faces", faces, {F, 3});
    w.dataset(g, "face_cell_offsets", offsets, {F + 1});
    Hid c = w.group(g, "cells");
    w.dataset(c, "face", cface, {C});
    w.dataset(c, "uv", cuv, {C, 3, 2});
    w.dataset(c, "side_kind", skind, {C, 3});
    w.dataset(c, "side_edge", sedge, {C, 3});
    w.dataset(c, "side_use", suse, {C, 3});
    w.dataset(c, "side_t", st, {C, 3, 2});
    w.dataset(c, "side_cubic", scubic, {C, 3, 4, 2});

    std::vector<int> enodes, eface, ecad;
    std::vector<std::int8_t> ekind;
    std::vector<double> euv, et, ecubic;
    for (const auto& [key, e] : b.edges) {
      enodes.insert(enodes.end(), {key.first, key.second});
      ekind.push_back(static_cast<std::int8_t>(e.kind));
      eface.push_back(e.face);
      euv.insert(euv.end(), {e.uv0[0], e.uv0[1], e.uv1[0], e.uv1[1]});
      ecad.push_back(e.edge);
      et.insert(et.end(), {e.t0, e.t1});
      for (const Vec2& p : e.cubic) ecubic.insert(ecubic.end(), {p[0], p[1]});
    }
    Hid e = w.group(g, "edges");
    w.dataset(e, "nodes", enodes, {E, 2});
    w.dataset(e, "kind", ekind, {E});
    w.dataset(e, "face", eface, {E});
    w.dataset(e, "uv", euv, {E, 2, 2});
    w.dataset(e, "cad_edge", ecad, {E});
    w.dataset(e, "t", et, {E, 2});
    w.dataset(e, "cubic", ecubic, {E, 4, 2});  // version 3

    // GS-points and the traversing edges' chains of sub-edges (version 2).
    const size_t G = b.gs_points.size(), K = b.chains.size();
    std::vector<int> gedge;
    std::vector<double> gt, gx;
    for (const auto& p : b.gs_points) {
      gedge.push_back(p.edge);
      gt.push_back(p.t);
      gx.insert(gx.end(), {p.x[0], p.x[1], p.x[2]});
    }
    Hid gs = w.group(g, "gs_points");
    w.dataset(gs, "cad_edge", gedge, {G});
    w.dataset(gs, "t", gt, {G});
    w.dataset(gs, "x", gx, {G, 3});
    std::vector<int> knodes, koff{0}, kgs, pface, pcad;
    std::vector<std::int8_t> pkind;
    std::vector<double> ks, puv, pt, pcubic;
    for (const auto& [key, ch] : b.chains) {
      knodes.insert(knodes.end(), {key.first, key.second});
      kgs.insert(kgs.end(), ch.gs.begin(), ch.gs.end());
      ks.insert(ks.end(), ch.s.begin(), ch.s.end());
      for (const auto& q : ch.pieces) {
        pkind.push_back(static_cast<std::int8_t>(q.kind));
        pface.push_back(q.face);
        puv.insert(puv.end(), {q.uv0[0], q.uv0[1], q.uv1[0], q.uv1[1]});
        pcad.push_back(q.edge);
        pt.insert(pt.end(), {q.t0, q.t1});
        for (const Vec2& p : q.cubic) pcubic.insert(pcubic.end(), {p[0], p[1]});
      }
      koff.push_back(static_cast<int>(kgs.size()));
    }
    const size_t KG = kgs.size(), P = pkind.size();
    Hid k = w.group(g, "chains");
    w.dataset(k, "nodes", knodes, {K, 2});
    w.dataset(k, "gs_offsets", koff, {K + 1});
    w.dataset(k, "gs", kgs, {KG});
    w.dataset(k, "s", ks, {KG});
    w.dataset(k, "piece_kind", pkind, {P});
    w.dataset(k, "piece_face", pface, {P});
    w.dataset(k, "piece_uv", puv, {P, 2, 2});
    w.dataset(k, "piece_cad_edge", pcad, {P});
    w.dataset(k, "piece_t", pt, {P, 2});
    w.dataset(k, "piece_cubic", pcubic, {P, 4, 2});  // version 3
  }
  {
    Hid g = w.group(file, "cad");
    w.attr(g, "n_faces", f.brep_counts.faces);
    w.attr(g, "n_edges", f.brep_counts.edges);
    w.attr(g, "n_vertices", f.brep_counts.vertices);
    w.attr(g, "brep_fnv1a64", fnv1a64_hex(f.brep_text));
    w.attr(g, "heal_gaps", static_cast<std::int8_t>(f.heal_gaps ? 1 : 0));
    w.text(g, "brep", f.brep_text);
  }
  {
    Hid g = w.group(file, "reference");
    w.attr(g, "volume", f.ref_volume);
    w.attr(g, "area", f.ref_area);
    w.attr(g, "closed_form", static_cast<std::int8_t>(f.closed_form ? 1 : 0));
  }
  {
    Hid g = w.group(file, "spacing");
    w.attr(g, "size_h", f.size_h);
    w.text(g, "json", f.spacing_json);
  }
  {
    Hid g = w.group(file, "provenance");
    w.attr(g, "tool_version", f.provenance.tool_version);
    w.attr(g, "input_name", f.provenance.input_name);
    w.attr(g, "input_hash", f.provenance.input_hash);
    w.attr(g, "hash_algorithm", std::string(kHashAlgorithm));
    w.text(g, "options", f.provenance.options);
  }
  {
    Hid g = w.group(file, "rules");
    std::vector<int> orders;
    for (const PrecomputedRules& r : f.rules) orders.push_back(r.order);
    w.dataset(g, "orders", orders, {orders.size()});
    for (const PrecomputedRules& r : f.rules) {
      const std::string name = "order_" + S(r.order);
      Hid q = w.group(g, name.c_str());
      w.attr(q, "order", r.order);
      w.dataset(q, "element_offsets", r.element_offsets, {r.element_offsets.size()});
      w.dataset(q, "element_points", flat(r.element_points), {r.element_points.size(), 3});
      w.dataset(q, "element_weights", r.element_weights, {r.element_weights.size()});
      w.dataset(q, "face_offsets", r.face_offsets, {r.face_offsets.size()});
      w.dataset(q, "face_points", flat(r.face_points), {r.face_points.size(), 3});
      w.dataset(q, "face_weights", r.face_weights, {r.face_weights.size()});
      w.dataset(q, "face_normals", flat(r.face_normals), {r.face_normals.size(), 3});
    }
  }
}

// ---------------------------------------------------------------------------------------------
/// Reads one object at a time; every failure throws Error(BadInput) naming the file and object.
class Reader {
 public:
  Reader(const std::string& where, hid_t file, hsize_t file_size)
      : where_(where), file_(file), size_(file_size) {}
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(ErrorKind::BadInput, where_ + ": " + what + kDamaged);
  }
  Hid group(const std::string& name) const {
    if (H5Lexists(file_, name.c_str(), H5P_DEFAULT) <= 0) fail("group " + name + " is missing");
    Hid g(H5Gopen2(file_, name.c_str(), H5P_DEFAULT), H5Gclose);
    if (!g.ok()) fail(name + " is not a readable group");
    return g;
  }

  template <class T>
  std::vector<T> array(const std::string& name, std::initializer_list<long long> shape,
                       std::vector<hsize_t>* dims_out = nullptr) const {
    Hid ds = dataset(name);
    Hid ftype(H5Dget_type(ds), H5Tclose);
    const H5T_class_t cls = ftype.ok() ? H5Tget_class(ftype) : H5T_NO_CLASS;
    const bool want_int = std::is_integral_v<T>;
    if (want_int ? (cls != H5T_INTEGER || H5Tget_sign(ftype) != H5T_SGN_2 ||
                    H5Tget_size(ftype) > sizeof(T))
                 : (cls != H5T_FLOAT || H5Tget_size(ftype) > sizeof(T)))
      fail("dataset " + name + " has the wrong dtype (expected " +
           (want_int ? "a signed integer of at most " + S(sizeof(T)) + " bytes"
                     : std::string("float64")) +
           ")");
    std::vector<hsize_t> d = dims(ds, name);
    bool match = d.size() == shape.size();
    for (size_t k = 0; match && k < d.size(); ++k)
      match = shape.begin()[k] < 0 || shape.begin()[k] == (long long)d[k];
    if (!match) {
      std::string want, got;
      for (long long s : shape) want.append(want.empty() ? "" : ",").append(s < 0 ? "*" : S(s));
      for (hsize_t s : d) got.append(got.empty() ? "" : ",").append(S(static_cast<long long>(s)));
      fail("dataset " + name + " has shape [" + got + "], expected [" + want + "]");
    }
    const size_t n = elements(ds, name, d, H5Tget_size(ftype));
    std::vector<T> out(n);
    if (n > 0 && H5Dread(ds, Types<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
      fail("dataset " + name + " cannot be read (truncated?)");
    if (dims_out) *dims_out = d;
    return out;
  }
  /// First dimension of a dataset whose other dimensions are given.
  template <class T>
  std::vector<T> array_n(const std::string& name, std::initializer_list<long long> shape,
                         size_t& n0) const {
    std::vector<hsize_t> d;
    std::vector<T> v = array<T>(name, shape, &d);
    n0 = static_cast<size_t>(d[0]);
    return v;
  }
  std::vector<Vec3> vec3s(const std::string& name, long long n, size_t* n_out = nullptr) const {
    std::vector<hsize_t> d;
    const std::vector<double> v = array<double>(name, {n, 3}, &d);
    std::vector<Vec3> out(d[0]);
    for (size_t i = 0; i < out.size(); ++i) out[i] = Vec3(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
    if (n_out) *n_out = out.size();
    return out;
  }

  std::string text(const std::string& name) const {
    Hid ds = dataset(name);
    Hid ftype(H5Dget_type(ds), H5Tclose);
    Hid space(H5Dget_space(ds), H5Sclose);
    if (!space.ok() || H5Sget_simple_extent_type(space) != H5S_SCALAR)
      fail("dataset " + name + " is not a scalar string");
    return read_string(ds, ftype, name, false);
  }
  Hid attribute(hid_t obj, const std::string& obj_name, const char* name) const {
    const std::string full = obj_name + "@" + name;
    if (H5Aexists(obj, name) <= 0) fail("attribute " + full + " is missing");
    Hid a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
    Hid space(a.ok() ? H5Aget_space(a) : -1, H5Sclose);
    if (!space.ok() || H5Sget_simple_extent_npoints(space) != 1)
      fail("attribute " + full + " is not a scalar");
    return a;
  }
  long long attr_int(hid_t obj, const std::string& obj_name, const char* name) const {
    Hid a = attribute(obj, obj_name, name);
    Hid t(H5Aget_type(a), H5Tclose);
    long long v = 0;
    if (!t.ok() || H5Tget_class(t) != H5T_INTEGER || H5Aread(a, H5T_NATIVE_LLONG, &v) < 0)
      fail("attribute " + obj_name + "@" + name + " is not an integer");
    return v;
  }
  double attr_double(hid_t obj, const std::string& obj_name, const char* name) const {
    Hid a = attribute(obj, obj_name, name);
    Hid t(H5Aget_type(a), H5Tclose);
    double v = 0;
    if (!t.ok() || H5Tget_class(t) != H5T_FLOAT || H5Aread(a, H5T_NATIVE_DOUBLE, &v) < 0)
      fail("attribute " + obj_name + "@" + name + " is not a float");
    return v;
  }
  std::string attr_string(hid_t obj, const std::string& obj_name, const char* name) const {
    Hid a = attribute(obj, obj_name, name);
    Hid t(H5Aget_type(a), H5Tclose);
    return read_string(a, t, obj_name + "@" + name, true);
  }

 private:
  Hid dataset(const std::string& name) const {
    if (H5Lexists(file_, name.c_str(), H5P_DEFAULT) <= 0) fail("dataset " + name + " is missing");
    Hid ds(H5Dopen2(file_, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!ds.ok()) fail(name + " is not a readable dataset");
    return ds;
  }
  std::vector<hsize_t> dims(hid_t ds, const std::string& name) const {
    Hid space(H5Dget_space(ds), H5Sclose);
    const int rank = space.ok() ? H5Sget_simple_extent_ndims(space) : -1;
    if (rank < 0 || rank > 8) fail("dataset " + name + " has an unreadable dataspace");
    std::vector<hsize_t> d(rank);
    if (rank > 0 && H5Sget_simple_extent_dims(space, d.data(), nullptr) < 0)
      fail("dataset " + name + " has an unreadable dataspace");
    return d;
  }
  /// Element count, refusing sizes the file cannot hold (a damaged header must not allocate).
  size_t elements(hid_t ds, const std::string& name, const std::vector<hsize_t>& d,
                  size_t type_size) const {
    const hsize_t limit = hsize_t(1) << 34;
    hsize_t n = 1;
    for (hsize_t x : d) {
      if (x > limit || (n *= x) > limit) fail("dataset " + name + " is impossibly large");
    }
    Hid dcpl(H5Dget_create_plist(ds), H5Pclose);
    const bool contiguous = dcpl.ok() && H5Pget_layout(dcpl) != H5D_CHUNKED;
    const hsize_t room = contiguous ? size_ : 1100 * H5Dget_storage_size(ds) + (hsize_t(1) << 20);
    if (n * type_size > room) fail("dataset " + name + " is larger than the file (truncated?)");
    return static_cast<size_t>(n);
  }
  std::string read_string(hid_t obj, hid_t ftype, const std::string& name, bool is_attr) const {
    if (ftype < 0 || H5Tget_class(ftype) != H5T_STRING) fail(name + " is not a string");
    auto rd = [&](hid_t mem, void* buf) {
      return is_attr ? H5Aread(obj, mem, buf)
                     : H5Dread(obj, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
    };
    if (H5Tis_variable_str(ftype) > 0) {
      Hid mem = string_type(H5T_VARIABLE);
      char* p = nullptr;
      if (!mem.ok() || rd(mem, &p) < 0) fail(name + " cannot be read");
      std::string s = p ? p : "";
      H5free_memory(p);
      return s;
    }
    const size_t n = H5Tget_size(ftype);
    if (n == 0 || n > size_) fail(name + " has an impossible length");
    Hid mem = string_type(n);
    std::string buf(n, '\0');
    if (!mem.ok() || rd(mem, buf.data()) < 0) fail(name + " cannot be read (truncated?)");
    buf.resize(std::min(buf.find('\0'), n));
    return buf;
  }

  std::string where_;
  hid_t file_;
  hsize_t size_;
};

NefemFile read_content(const Reader& r, hid_t file, const std::string& path) {
  NefemFile f;
  const std::string format = r.attr_string(file, "/", "format");
  if (format != "nefem") r.fail("root attribute format is \"" + format + "\", expected \"nefem\"");
  const long long version = r.attr_int(file, "/", "version");
  if (version < kOldestFormatVersion || version > kFormatVersion)
    throw Error(ErrorKind::BadInput,
                path + ": format version " + S(version) + " is not supported (this nefem reads " +
                    S(kOldestFormatVersion) + " to " + S(kFormatVersion) +
                    "); read it with the nefem that wrote it, or re-create it with `nefem mesh`");

  surface::BoundaryMesh& b = f.mesh.boundary;
  size_t N = 0, T = 0, F = 0, C = 0, E = 0;
  b.nodes = r.vec3s("/mesh/nodes", -1, &N);
  const std::vector<int> tets = r.array_n<int>("/mesh/tets", {-1, 4}, T);
  f.mesh.tets.resize(T);
  for (size_t i = 0; i < T; ++i) std::copy_n(&tets[4 * i], 4, f.mesh.tets[i].begin());
  const long long n = static_cast<long long>(N);
  f.tet_kinds = r.array<std::int8_t>("/mesh/tet_kinds", {(long long)T});
  {
    const auto on = r.array<std::int8_t>("/mesh/node_class/on", {n});
    const auto entity = r.array<int>("/mesh/node_class/entity", {n});
    const auto t = r.array<double>("/mesh/node_class/t", {n});
    const auto uv = r.array<double>("/mesh/node_class/uv", {n, 2});
    b.classes.resize(N);
    for (size_t i = 0; i < N; ++i)
      b.classes[i] = {static_cast<surface::NodeOn>(on[i]), entity[i], t[i],
                      Vec2(uv[2 * i], uv[2 * i + 1])};
  }
  {
    const auto faces = r.array_n<int>("/boundary/faces", {-1, 3}, F);
    const auto offsets = r.array<std::int64_t>("/boundary/face_cell_offsets", {(long long)F + 1});
    const auto cface = r.array_n<int>("/boundary/cells/face", {-1}, C);
    const long long c = static_cast<long long>(C);
    const auto cuv = r.array<double>("/boundary/cells/uv", {c, 3, 2});
    const auto skind = r.array<std::int8_t>("/boundary/cells/side_kind", {c, 3});
    const auto sedge = r.array<int>("/boundary/cells/side_edge", {c, 3});
    const auto suse = r.array<int>("/boundary/cells/side_use", {c, 3});
    const auto st = r.array<double>("/boundary/cells/side_t", {c, 3, 2});
    const auto scubic = r.array<double>("/boundary/cells/side_cubic", {c, 3, 4, 2});
    // The offsets index the cell arrays: check them before use.
    if (offsets[0] != 0 || offsets[F] != c)
      r.fail("/boundary/face_cell_offsets must run from 0 to the cell count " + S(c));
    for (size_t i = 0; i < F; ++i)
      if (offsets[i + 1] < offsets[i])
        r.fail("/boundary/face_cell_offsets[" + S(i + 1) + "] = " + S(offsets[i + 1]) +
               " decreases");
    b.faces.resize(F);
    for (size_t i = 0; i < F; ++i) {
      surface::BoundaryFace& bf = b.faces[i];
      std::copy_n(&faces[3 * i], 3, bf.nodes.begin());
      for (std::int64_t k = offsets[i]; k < offsets[i + 1]; ++k) {
        surface::CellSpec cell;
        cell.face = cface[k];
        for (int j = 0; j < 3; ++j) {
          cell.uv[j] = Vec2(cuv[6 * k + 2 * j], cuv[6 * k + 2 * j + 1]);
          surface::CellSideSpec& s = cell.sides[j];
          const size_t q = 3 * k + j;
          s.kind = static_cast<surface::SideKind>(skind[q]);
          s.edge = sedge[q];
          s.use = suse[q];
          s.t0 = st[2 * q];
          s.t1 = st[2 * q + 1];
          for (int m = 0; m < 4; ++m)
            s.cubic[m] = Vec2(scubic[8 * q + 2 * m], scubic[8 * q + 2 * m + 1]);
        }
        bf.cells.push_back(cell);
      }
    }
  }
  {
    const auto enodes = r.array_n<int>("/boundary/edges/nodes", {-1, 2}, E);
    const long long e = static_cast<long long>(E);
    const auto kind = r.array<std::int8_t>("/boundary/edges/kind", {e});
    const auto face = r.array<int>("/boundary/edges/face", {e});
    const auto uv = r.array<double>("/boundary/edges/uv", {e, 2, 2});
    const auto cad = r.array<int>("/boundary/edges/cad_edge", {e});
    const auto t = r.array<double>("/boundary/edges/t", {e, 2});
    // Cubic sub-edges (version 3); before it, every control point is zero.
    const auto cubic = version >= 3 ? r.array<double>("/boundary/edges/cubic", {e, 4, 2})
                                    : std::vector<double>(8 * E, 0.0);
    for (size_t i = 0; i < E; ++i) {
      const std::pair<int, int> key{enodes[2 * i], enodes[2 * i + 1]};
      if (i > 0 && !(std::pair<int, int>{enodes[2 * i - 2], enodes[2 * i - 1]} < key))
        r.fail("/boundary/edges/nodes[" + S(i) + "] is not in strictly increasing order");
      surface::EdgeCurveSpec& spec = b.edges[key];
      spec.kind = static_cast<surface::SideKind>(kind[i]);
      spec.face = face[i];
      spec.uv0 = Vec2(uv[4 * i], uv[4 * i + 1]);
      spec.uv1 = Vec2(uv[4 * i + 2], uv[4 * i + 3]);
      spec.edge = cad[i];
      spec.t0 = t[2 * i];
      spec.t1 = t[2 * i + 1];
      for (int m = 0; m < 4; ++m)
        spec.cubic[m] = Vec2(cubic[8 * i + 2 * m], cubic[8 * i + 2 * m + 1]);
    }
  }
  if (version >= 2) {
    size_t G = 0, K = 0, KG = 0, P = 0;
    const auto gedge = r.array_n<int>("/boundary/gs_points/cad_edge", {-1}, G);
    const auto gt = r.array<double>("/boundary/gs_points/t", {(long long)G});
    const auto gx = r.vec3s("/boundary/gs_points/x", (long long)G);
    for (size_t i = 0; i < G; ++i) b.gs_points.push_back({gedge[i], gt[i], gx[i]});
    const auto knodes = r.array_n<int>("/boundary/chains/nodes", {-1, 2}, K);
    const auto koff = r.array<int>("/boundary/chains/gs_offsets", {(long long)K + 1});
    const auto kgs = r.array_n<int>("/boundary/chains/gs", {-1}, KG);
    const auto ks = r.array<double>("/boundary/chains/s", {(long long)KG});
    const auto pkind = r.array_n<std::int8_t>("/boundary/chains/piece_kind", {-1}, P);
    const auto pface = r.array<int>("/boundary/chains/piece_face", {(long long)P});
    const auto puv = r.array<double>("/boundary/chains/piece_uv", {(long long)P, 2, 2});
    const auto pcad = r.array<int>("/boundary/chains/piece_cad_edge", {(long long)P});
    const auto pt = r.array<double>("/boundary/chains/piece_t", {(long long)P, 2});
    const auto pcubic = version >= 3
                            ? r.array<double>("/boundary/chains/piece_cubic", {(long long)P, 4, 2})
                            : std::vector<double>(8 * P, 0.0);
    if (P != KG + K)
      r.fail("/boundary/chains: " + S(P) + " pieces for " + S(K) + " chains and " + S(KG) +
             " GS-points (expected one more piece than GS-points per chain)");
    size_t piece = 0;
    for (size_t i = 0; i < K; ++i) {
      const std::pair<int, int> key{knodes[2 * i], knodes[2 * i + 1]};
      if (i > 0 && !(std::pair<int, int>{knodes[2 * i - 2], knodes[2 * i - 1]} < key))
        r.fail("/boundary/chains/nodes[" + S(i) + "] is not in strictly increasing order");
      const int lo = koff[i], hi = koff[i + 1];
      if (lo < 0 || hi < lo || hi > (int)KG || (i == 0 && lo != 0) || (i + 1 == K && hi != (int)KG))
        r.fail("/boundary/chains/gs_offsets[" + S(i) + "] is out of range");
      surface::EdgeChain& ch = b.chains[key];
      for (int j = lo; j < hi; ++j) ch.gs.push_back(kgs[j]), ch.s.push_back(ks[j]);
      for (int j = lo; j <= hi; ++j, ++piece) {
        surface::SubEdgeSpec q;
        q.kind = static_cast<surface::SideKind>(pkind[piece]);
        q.face = pface[piece];
        q.uv0 = Vec2(puv[4 * piece], puv[4 * piece + 1]);
        q.uv1 = Vec2(puv[4 * piece + 2], puv[4 * piece + 3]);
        q.edge = pcad[piece];
        q.t0 = pt[2 * piece];
        q.t1 = pt[2 * piece + 1];
        for (int m = 0; m < 4; ++m)
          q.cubic[m] = Vec2(pcubic[8 * piece + 2 * m], pcubic[8 * piece + 2 * m + 1]);
        ch.pieces.push_back(q);
      }
    }
  }
  {
    Hid g = r.group("/cad");
    auto count = [&](const char* name) {
      const long long v = r.attr_int(g, "/cad", name);
      if (v < 0 || v > (1 << 30))
        r.fail("attribute /cad@" + std::string(name) + " = " + S(v) + " is out of range");
      return static_cast<int>(v);
    };
    f.brep_counts = {count("n_faces"), count("n_edges"), count("n_vertices")};
    f.brep_text = r.text("/cad/brep");
    if (r.attr_string(g, "/cad", "brep_fnv1a64") != fnv1a64_hex(f.brep_text))
      r.fail("dataset /cad/brep does not match its checksum /cad@brep_fnv1a64");
    if (H5Aexists(g, "heal_gaps") > 0) {  // absent in files before it: not healed
      const long long h = r.attr_int(g, "/cad", "heal_gaps");
      if (h != 0 && h != 1) r.fail("attribute /cad@heal_gaps = " + S(h) + " is not 0 or 1");
      f.heal_gaps = h == 1;
    }
  }
  {
    Hid g = r.group("/reference");
    f.ref_volume = r.attr_double(g, "/reference", "volume");
    f.ref_area = r.attr_double(g, "/reference", "area");
    const long long cf = r.attr_int(g, "/reference", "closed_form");
    if (cf != 0 && cf != 1)
      r.fail("attribute /reference@closed_form = " + S(cf) + " is not 0 or 1");
    f.closed_form = cf == 1;
  }
  {
    Hid g = r.group("/spacing");
    f.size_h = r.attr_double(g, "/spacing", "size_h");
    f.spacing_json = r.text("/spacing/json");
  }
  {
    Hid g = r.group("/provenance");
    f.provenance.tool_version = r.attr_string(g, "/provenance", "tool_version");
    f.provenance.input_name = r.attr_string(g, "/provenance", "input_name");
    f.provenance.input_hash = r.attr_string(g, "/provenance", "input_hash");
    const std::string algo = r.attr_string(g, "/provenance", "hash_algorithm");
    if (algo != kHashAlgorithm)
      r.fail("attribute /provenance@hash_algorithm is \"" + algo + "\", expected fnv1a-64");
    f.provenance.options = r.text("/provenance/options");
  }
  {
    r.group("/rules");
    size_t R = 0;
    const auto orders = r.array_n<int>("/rules/orders", {-1}, R);
    for (size_t i = 0; i < R; ++i) {
      const std::string g = "/rules/order_" + S(orders[i]);
      Hid grp = r.group(g);
      PrecomputedRules q;
      q.order = orders[i];
      if (r.attr_int(grp, g, "order") != q.order)
        r.fail("attribute " + g + "@order does not match its name");
      size_t np = 0, nf = 0;
      q.element_offsets = r.array<std::int64_t>(g + "/element_offsets", {(long long)T + 1});
      q.element_points = r.vec3s(g + "/element_points", -1, &np);
      q.element_weights = r.array<double>(g + "/element_weights", {(long long)np});
      q.face_offsets = r.array<std::int64_t>(g + "/face_offsets", {(long long)F + 1});
      q.face_points = r.vec3s(g + "/face_points", -1, &nf);
      q.face_weights = r.array<double>(g + "/face_weights", {(long long)nf});
      q.face_normals = r.vec3s(g + "/face_normals", (long long)nf);
      f.rules.push_back(std::move(q));
    }
  }
  return f;
}

bool is_hex16(const std::string& s) {
  return s.size() == 16 && std::all_of(s.begin(), s.end(), [](char c) {
           return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
         });
}

}  // namespace

// ---------------------------------------------------------------------------------------------
BrepCounts counts_of(const cad::Model& m) {
  return {m.num_faces(), m.num_edges(), m.num_vertices()};
}

void validate(const NefemFile& f, const std::string& where, ErrorKind kind) {
  const Checker c(where, kind);
  const surface::BoundaryMesh& b = f.mesh.boundary;
  const long long N = static_cast<long long>(b.nodes.size());
  const BrepCounts& k = f.brep_counts;
  if (k.faces < 0 || k.edges < 0 || k.vertices < 0) c.fail("/cad: negative entity counts");
  if (f.brep_text.empty()) c.fail("/cad/brep is empty (the file must embed its B-rep)");
  c.text("/cad/brep", f.brep_text);

  for (long long i = 0; i < N; ++i) c.finite(at("/mesh/nodes", i), b.nodes[i]);
  if (static_cast<long long>(b.classes.size()) != N)
    c.fail("/mesh/node_class has " + S(b.classes.size()) + " entries for " + S(N) + " nodes");
  for (long long i = 0; i < N; ++i) {
    const surface::NodeClass& nc = b.classes[i];
    const int on = static_cast<int>(nc.on);
    c.code(at("/mesh/node_class/on", i), on, 4, "NodeOn");
    const std::string ds = at("/mesh/node_class/entity", i);
    switch (nc.on) {
      case surface::NodeOn::Volume:
        if (nc.entity != -1) c.fail(ds + " = " + S(nc.entity) + ", expected -1 for a volume node");
        break;
      case surface::NodeOn::Face:
        c.id(ds, nc.entity, k.faces, "CAD face");
        break;
      case surface::NodeOn::Edge:
        c.id(ds, nc.entity, k.edges, "CAD edge");
        break;
      case surface::NodeOn::Vertex:
        c.id(ds, nc.entity, k.vertices, "CAD vertex");
        break;
    }
    c.finite(at("/mesh/node_class/t", i), nc.t);
    c.finite(at("/mesh/node_class/uv", i), nc.uv);
  }

  auto node_ids = [&](const std::string& ds, size_t i, const auto& ids) {
    for (size_t j = 0; j < ids.size(); ++j) {
      c.id(at(ds, i, j), ids[j], N, "node");
      for (size_t m = 0; m < j; ++m)
        if (ids[m] == ids[j]) c.fail(at(ds, i) + " repeats node " + S(ids[j]));
    }
  };
  for (size_t i = 0; i < f.mesh.tets.size(); ++i) node_ids("/mesh/tets", i, f.mesh.tets[i]);
  if (f.tet_kinds.size() != f.mesh.tets.size())
    c.fail("/mesh/tet_kinds has " + S(f.tet_kinds.size()) + " entries for " +
           S(f.mesh.tets.size()) + " tets");
  for (size_t i = 0; i < f.tet_kinds.size(); ++i)
    c.code(at("/mesh/tet_kinds", i), f.tet_kinds[i], 3, "TetKind");

  size_t cell_id = 0;
  for (size_t i = 0; i < b.faces.size(); ++i) {
    node_ids("/boundary/faces", i, b.faces[i].nodes);
    if (b.faces[i].cells.empty()) c.fail(at("/boundary/faces", i) + " has no integration cell");
    for (const surface::CellSpec& cell : b.faces[i].cells) {
      const size_t ci = cell_id++;
      c.id(at("/boundary/cells/face", ci), cell.face, k.faces, "CAD face");
      for (int j = 0; j < 3; ++j) {
        const surface::CellSideSpec& s = cell.sides[j];
        c.finite(at("/boundary/cells/uv", ci, j), cell.uv[j]);
        c.code(at("/boundary/cells/side_kind", ci, j), static_cast<int>(s.kind), 3, "SideKind");
        const std::string de = at("/boundary/cells/side_edge", ci, j);
        if (s.kind == surface::SideKind::CadEdge) {
          c.id(de, s.edge, k.edges, "CAD edge");
          if (s.use < 0)
            c.fail(at("/boundary/cells/side_use", ci, j) + " = " + S(s.use) +
                   " is not an edge use");
        } else {
          c.id_or_none(de, s.edge, k.edges, "CAD edge");
          if (s.use < -1)
            c.fail(at("/boundary/cells/side_use", ci, j) + " = " + S(s.use) +
                   " is not an edge use");
        }
        c.finite(at("/boundary/cells/side_t", ci, j) + "[0]", s.t0);
        c.finite(at("/boundary/cells/side_t", ci, j) + "[1]", s.t1);
        for (int m = 0; m < 4; ++m)
          c.finite(at("/boundary/cells/side_cubic", ci, j) + "[" + S(m) + "]", s.cubic[m]);
      }
    }
  }

  size_t ei = 0;
  for (const auto& [key, e] : b.edges) {
    const std::string dn = at("/boundary/edges/nodes", ei);
    c.id(dn + "[0]", key.first, N, "node");
    c.id(dn + "[1]", key.second, N, "node");
    if (key.first >= key.second) c.fail(dn + " is not ordered smaller node first");
    c.code(at("/boundary/edges/kind", ei), static_cast<int>(e.kind), 3, "SideKind");
    const std::string df = at("/boundary/edges/face", ei), dc = at("/boundary/edges/cad_edge", ei);
    if (e.kind != surface::SideKind::CadEdge)
      c.id(df, e.face, k.faces, "CAD face");
    else
      c.id_or_none(df, e.face, k.faces, "CAD face");
    if (e.kind == surface::SideKind::CadEdge)
      c.id(dc, e.edge, k.edges, "CAD edge");
    else
      c.id_or_none(dc, e.edge, k.edges, "CAD edge");
    c.finite(at("/boundary/edges/uv", ei, 0), e.uv0);
    c.finite(at("/boundary/edges/uv", ei, 1), e.uv1);
    c.finite(at("/boundary/edges/t", ei, 0), e.t0);
    c.finite(at("/boundary/edges/t", ei, 1), e.t1);
    for (int m = 0; m < 4; ++m) c.finite(at("/boundary/edges/cubic", ei, m), e.cubic[m]);
    ++ei;
  }

  for (size_t i = 0; i < b.gs_points.size(); ++i) {
    const auto& p = b.gs_points[i];
    c.id(at("/boundary/gs_points/cad_edge", i), p.edge, k.edges, "CAD edge");
    c.finite(at("/boundary/gs_points/t", i), p.t);
    c.finite(at("/boundary/gs_points/x", i), p.x);
  }
  size_t ki = 0;
  for (const auto& [key, ch] : b.chains) {
    const std::string dn = at("/boundary/chains/nodes", ki);
    c.id(dn + "[0]", key.first, N, "node");
    c.id(dn + "[1]", key.second, N, "node");
    if (key.first >= key.second) c.fail(dn + " is not ordered smaller node first");
    if (b.edges.count(key)) c.fail(dn + " is also a single-curve edge in /boundary/edges");
    if (ch.gs.empty() || ch.s.size() != ch.gs.size() || ch.pieces.size() != ch.gs.size() + 1)
      c.fail(dn +
             ": a chain needs at least one GS-point, one s per GS-point and one more sub-edge");
    for (size_t j = 0; j < ch.gs.size(); ++j) {
      c.id(dn + " GS-point " + S(j), ch.gs[j], b.gs_points.size(), "GS-point");
      if (!(ch.s[j] > (j == 0 ? 0.0 : ch.s[j - 1]) && ch.s[j] < 1))
        c.fail(dn + ": its s splits must increase strictly inside (0,1)");
    }
    for (size_t j = 0; j < ch.pieces.size(); ++j) {
      const auto& q = ch.pieces[j];
      const std::string dp = dn + " sub-edge " + S(j);
      c.code(dp + " kind", static_cast<int>(q.kind), 3, "SideKind");
      if (q.kind == surface::SideKind::CadEdge)
        c.id(dp + " CAD edge", q.edge, k.edges, "CAD edge");
      else
        c.id(dp + " face", q.face, k.faces, "CAD face");
      c.finite(dp + " uv0", q.uv0);
      c.finite(dp + " uv1", q.uv1);
      c.finite(dp + " t0", q.t0);
      c.finite(dp + " t1", q.t1);
      for (int m = 0; m < 4; ++m) c.finite(dp + " cubic[" + S(m) + "]", q.cubic[m]);
    }
    ++ki;
  }

  if (!std::isfinite(f.ref_volume) || f.ref_volume < 0)
    c.fail("/reference@volume must be finite and >= 0");
  if (!std::isfinite(f.ref_area) || f.ref_area < 0)
    c.fail("/reference@area must be finite and >= 0");
  if (!std::isfinite(f.size_h) || f.size_h <= 0) c.fail("/spacing@size_h must be finite and > 0");
  c.text("/spacing/json", f.spacing_json);
  if (!f.spacing_json.empty() && !nlohmann::json::accept(f.spacing_json))
    c.fail("/spacing/json is not valid JSON");
  const Provenance& p = f.provenance;
  c.text("/provenance@tool_version", p.tool_version);
  c.text("/provenance@input_name", p.input_name);
  c.text("/provenance/options", p.options);
  if (!p.input_hash.empty() && !is_hex16(p.input_hash))
    c.fail("/provenance@input_hash \"" + p.input_hash +
           "\" is not 16 lowercase hex digits (FNV-1a 64)");
  validate_rules(c, f);
}

AtomicFile stage(const NefemFile& f, const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  validate(f, path, ErrorKind::Internal);
  AtomicFile out(path);  // refuses a directory or a device before any work
  // The file is built in memory (HDF5's core driver, no backing store) and its image written by
  // AtomicFile: HDF5 never meets a disk error (a full disk made its close fail, and its exit
  // handler then crashed on the half-closed file), and the error names the real cause.
  Writer w(path);
  Hid fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  Hid fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
  w.check(fapl.ok() && fcpl.ok() && H5Pset_fapl_core(fapl, size_t(1) << 20, false) >= 0 &&
              H5Pset_libver_bounds(fapl, H5F_LIBVER_EARLIEST, H5F_LIBVER_V18) >= 0 &&
              H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG) >= 0 &&
              H5Pset_obj_track_times(fcpl, false) >= 0,
          "file property lists");
  std::string image;
  {
    Hid file(H5Fcreate(out.temporary().c_str(), H5F_ACC_TRUNC, fcpl, fapl), H5Fclose);
    w.check(file.ok(), "the file");
    write_content(f, file, w);
    w.check(H5Fflush(file, H5F_SCOPE_GLOBAL) >= 0, "the file (flush)");
    const ssize_t n = H5Fget_file_image(file, nullptr, 0);
    w.check(n > 0, "the file image");
    image.resize(static_cast<size_t>(n));
    w.check(H5Fget_file_image(file, image.data(), image.size()) == n, "the file image");
    w.check(file.close() >= 0, "the file (close)");
  }
  out.open();
  out.write(image);
  return out;
}

void write(const NefemFile& f, const std::string& path) {
  stage(f, path).commit();
}

NefemFile read(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw Error(ErrorKind::BadInput,
                path + ": no such file; check the path (nefem mesh writes .nefem.h5 files)");
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(ErrorKind::BadInput, path + ": not a regular file; pass a .nefem.h5 file");
  if (!std::ifstream(path, std::ios::binary))
    throw Error(ErrorKind::BadInput,
                path + ": cannot be opened for reading; check its permissions");
  const auto size = std::filesystem::file_size(path, ec);
  if (ec || H5Fis_hdf5(path.c_str()) <= 0)
    throw Error(ErrorKind::BadInput,
                path + ": not an HDF5 file; pass a .nefem.h5 file written by `nefem mesh`");
  Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok())
    throw Error(ErrorKind::BadInput,
                path + ": the HDF5 file cannot be opened (truncated or damaged)" + kDamaged);
  const Reader r(path, file, size);
  NefemFile f = read_content(r, file, path);
  validate(f, path, ErrorKind::BadInput);
  return f;
}

cad::Model load_model(const NefemFile& f, const std::string& where) {
  const cad::ReferenceFigures ref{f.ref_volume, f.ref_area, f.closed_form};
  cad::LoadOptions lo;
  lo.heal_gaps = f.heal_gaps;
  cad::Model m = cad::load_brep_text(f.brep_text, where, lo, ref);
  const BrepCounts got = counts_of(m);
  if (!(got == f.brep_counts))
    throw Error(ErrorKind::BadInput, where + ": the embedded B-rep has " + S(got.faces) +
                                         " faces, " + S(got.edges) + " edges, " + S(got.vertices) +
                                         " vertices but /cad records " + S(f.brep_counts.faces) +
                                         ", " + S(f.brep_counts.edges) + ", " +
                                         S(f.brep_counts.vertices) + kDamaged);
  return m;
}

std::string fnv1a64_hex(std::string_view bytes) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char ch : bytes) {
    h ^= ch;
    h *= 1099511628211ull;
  }
  static constexpr char digits[] = "0123456789abcdef";
  std::string out(16, '0');
  for (int i = 15; i >= 0; --i, h >>= 4) out[i] = digits[h & 15];
  return out;
}

std::string hash_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw Error(ErrorKind::BadInput,
                path + ": cannot be read to hash it; check the path and permissions");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error(ErrorKind::BadInput, path + ": read error while hashing it");
  return fnv1a64_hex(bytes);
}

}  // namespace nefem::io
