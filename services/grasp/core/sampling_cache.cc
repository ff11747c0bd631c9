// The sampled model grasps' cache (sampling.h): the key and the text file format.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "services/grasp/core/sampling.h"

namespace cell::grasp {
namespace {

constexpr absl::string_view kMagic = "CELLGRS1";

// FNV-1a 64 over raw bytes.
class Fnv {
 public:
  void Bytes(const void* data, size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) {
      hash_ ^= p[i];
      hash_ *= 0x100000001b3ull;
    }
  }
  template <typename T>
  void Put(const T& v) {
    Bytes(&v, sizeof(v));
  }
  void Put(const std::string& s) {
    Put<uint64_t>(s.size());
    Bytes(s.data(), s.size());
  }
  void Put(const Eigen::Isometry3d& X) {
    for (int i = 0; i < 12; ++i) Put<double>(X.matrix()(i % 3, i / 3));
  }
  void Put(const std::vector<model::PlacedShape>& shapes) {
    Put<uint64_t>(shapes.size());
    for (const model::PlacedShape& s : shapes) {
      Put<int>(static_cast<int>(s.shape.type));
      for (int k = 0; k < 3; ++k) Put<double>(s.shape.size[k]);
      Put<double>(s.shape.radius);
      Put<double>(s.shape.length);
      Put(s.X_parent_shape);
    }
  }
  uint64_t value() const { return hash_; }

 private:
  uint64_t hash_ = 0xcbf29ce484222325ull;
};

std::string OneLine(const std::string& s) {
  std::string out = s;
  for (char& c : out) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return out;
}

void PutNumbers(std::string& out, absl::string_view key, const double* v, int n) {
  absl::StrAppend(&out, key);
  for (int i = 0; i < n; ++i) absl::StrAppendFormat(&out, " %.17g", v[i]);
  out += '\n';
}

class LineReader {
 public:
  explicit LineReader(const std::string& text) : lines_(absl::StrSplit(text, '\n')) {
    if (!lines_.empty() && lines_.back().empty()) lines_.pop_back();  // the final newline
  }
  absl::Status Error(const std::string& what) const {
    return absl::InvalidArgumentError(absl::StrCat("model grasp cache line ", line_, ": ", what));
  }
  // The next line, which must start with `key`; the rest after one space in *rest.
  absl::Status Next(absl::string_view key, absl::string_view* rest) {
    if (next_ >= lines_.size()) {
      line_ = static_cast<int>(next_) + 1;
      return Error(absl::StrCat("truncated: expected '", key, "'"));
    }
    const absl::string_view l = lines_[next_++];
    line_ = static_cast<int>(next_);
    if (l.substr(0, key.size()) != key || (l.size() > key.size() && l[key.size()] != ' ')) {
      return Error(absl::StrCat("expected '", key, "', got '", l.substr(0, 40), "'"));
    }
    *rest = l.size() > key.size() ? l.substr(key.size() + 1) : absl::string_view();
    return absl::OkStatus();
  }
  absl::Status Numbers(absl::string_view key, double* v, int n) {
    absl::string_view rest;
    if (absl::Status s = Next(key, &rest); !s.ok()) return s;
    const std::vector<absl::string_view> parts = absl::StrSplit(rest, ' ', absl::SkipEmpty());
    if (static_cast<int>(parts.size()) != n) {
      return Error(absl::StrCat("'", key, "' needs ", n, " numbers, has ", parts.size()));
    }
    for (int i = 0; i < n; ++i) {
      if (!absl::SimpleAtod(parts[i], &v[i]) || !std::isfinite(v[i])) {
        return Error(absl::StrCat("'", key, "': '", parts[i], "' is not a finite number"));
      }
    }
    return absl::OkStatus();
  }
  bool done() const { return next_ >= lines_.size(); }
  int line() const { return line_; }

 private:
  std::vector<absl::string_view> lines_;
  size_t next_ = 0;
  int line_ = 0;
};

absl::Status ParseContact(LineReader& in, Contact* c, absl::string_view key) {
  double v[6];
  if (absl::Status s = in.Numbers(key, v, 6); !s.ok()) return s;
  c->p = Eigen::Vector3d(v[0], v[1], v[2]);
  c->n = Eigen::Vector3d(v[3], v[4], v[5]);
  return absl::OkStatus();
}

absl::Status ParseGrasp(LineReader& in, ModelGrasp* g) {
  absl::string_view rest;
  if (absl::Status s = in.Next("grasp", &rest); !s.ok()) return s;
  if (rest.empty()) return in.Error("empty grasp name");
  g->name = std::string(rest);
  double source = 0;
  if (absl::Status s = in.Numbers("source", &source, 1); !s.ok()) return s;
  if (source != 1 && source != 2 && source != 3) {
    return in.Error(absl::StrCat("source ", source, " is not 1, 2 or 3"));
  }
  g->source = static_cast<Source>(static_cast<int>(source));
  double X[12];
  if (absl::Status s = in.Numbers("X_P_T", X, 12); !s.ok()) return s;
  g->X_P_T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 12; ++i) g->X_P_T.matrix()(i / 4, i % 4) = X[i];
  double c[6];
  if (absl::Status s = in.Numbers("contact", c, 6); !s.ok()) return s;
  if ((c[0] != 0 && c[0] != 1) || c[5] < 0 || c[5] >= kRejectionCount || c[5] != std::floor(c[5])) {
    return in.Error("'contact' found must be 0 or 1 and the rejection a RejectionReason");
  }
  ContactResult& r = g->contact;
  r.found = c[0] == 1;
  r.width = c[1];
  r.antipodality = c[2];
  r.friction_margin = c[3];
  r.patch_radius = c[4];
  r.rejection = static_cast<Rejection>(static_cast<int>(c[5]));
  if (absl::Status s = ParseContact(in, &r.left, "left"); !s.ok()) return s;
  if (absl::Status s = ParseContact(in, &r.right, "right"); !s.ok()) return s;
  if (absl::Status s = in.Next("detail", &rest); !s.ok()) return s;
  r.detail = std::string(rest);
  return in.Next("end", &rest);
}

}  // namespace

std::string ModelGraspsKey(const model::TriangleMesh& mesh, const Gripper& g,
                           const ModelSamplingOptions& o) {
  Fnv h;
  h.Put(std::string(kMagic));
  h.Put<uint64_t>(mesh.vertices.size());
  for (const Eigen::Vector3f& v : mesh.vertices) h.Bytes(v.data(), 3 * sizeof(float));
  h.Put<uint64_t>(mesh.triangles.size());
  for (const Eigen::Vector3i& t : mesh.triangles) h.Bytes(t.data(), 3 * sizeof(int));
  for (double v : {g.width_min, g.width_max, g.force_max, g.pad_length, g.pad_width,
                   g.friction_coefficient, g.pad_center_z}) {
    h.Put<double>(v);
  }
  h.Put(g.palm);
  h.Put(g.finger);
  for (int v : {o.surface_samples, o.approach_angles, o.depths, o.max_grasps, o.contact.rays_x,
                o.contact.rays_z}) {
    h.Put<int>(v);
  }
  for (double v : {o.min_antipodality, o.contact.friction_coefficient, o.contact.patch_tolerance,
                   o.contact.max_centre_offset}) {
    h.Put<double>(v);
  }
  for (int i = 0; i < 3; ++i) h.Put<double>(o.p_P_com[i]);
  h.Put<uint64_t>(o.seed);
  // The ranking's version: a cache file written under another ranking is stale.
  h.Put<int>(3);
  return absl::StrFormat("%016x", h.value());
}

std::string SerializeModelGrasps(const std::vector<ModelGrasp>& grasps) {
  std::string out = absl::StrCat(kMagic, "\ncount ", grasps.size(), "\n");
  for (const ModelGrasp& g : grasps) {
    absl::StrAppend(&out, "grasp ", OneLine(g.name), "\nsource ", static_cast<int>(g.source), "\n");
    double X[12];
    for (int i = 0; i < 12; ++i) X[i] = g.X_P_T.matrix()(i / 4, i % 4);
    PutNumbers(out, "X_P_T", X, 12);
    const ContactResult& r = g.contact;
    const double c[6] = {r.found ? 1.0 : 0.0, r.width,        r.antipodality,
                         r.friction_margin,   r.patch_radius, static_cast<double>(r.rejection)};
    PutNumbers(out, "contact", c, 6);
    for (const auto& [key, contact] : {std::pair{"left", &r.left}, std::pair{"right", &r.right}}) {
      const double v[6] = {contact->p.x(), contact->p.y(), contact->p.z(),
                           contact->n.x(), contact->n.y(), contact->n.z()};
      PutNumbers(out, key, v, 6);
    }
    absl::StrAppend(&out, r.detail.empty() ? "detail" : "detail " + OneLine(r.detail), "\nend\n");
  }
  return out;
}

absl::StatusOr<std::vector<ModelGrasp>> ParseModelGrasps(const std::string& text) {
  LineReader in(text);
  absl::string_view rest;
  if (absl::Status s = in.Next(kMagic, &rest); !s.ok() || !rest.empty()) {
    return absl::InvalidArgumentError("model grasp cache line 1: no CELLGRS1 header");
  }
  double count = 0;
  if (absl::Status s = in.Numbers("count", &count, 1); !s.ok()) return s;
  if (count < 0 || count != std::floor(count) || count > 1e6) {
    return in.Error(absl::StrCat("count ", count, " is not a grasp count"));
  }
  std::vector<ModelGrasp> grasps(static_cast<size_t>(count));
  for (ModelGrasp& g : grasps) {
    if (absl::Status s = ParseGrasp(in, &g); !s.ok()) return s;
  }
  if (!in.done()) {
    return absl::InvalidArgumentError(absl::StrCat("model grasp cache line ", in.line() + 1,
                                                   ": trailing content after the last grasp"));
  }
  return grasps;
}

}  // namespace cell::grasp
