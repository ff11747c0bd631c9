// The part model's content digest and its on-disk cache file.
//
// File layout (little-endian, as the cell's x86-64 and arm64 hosts are):
//   "CELLMDL1" | u32 version | str digest | u32 n | n × (3 f32 point) | n × (3 f32 normal)
//   | f64 diameter | 3 f64 centroid | u32 m | m × (12 f64, X_PP' rows of [R t]) | str blob
//   | 32 bytes SHA-256 of everything before
// with str = u64 length + bytes.
#include <openssl/evp.h>

#include <unistd.h>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "services/perception/core/model_internal.h"

namespace cell::perception::internal {
namespace {

constexpr std::string_view kMagic = "CELLMDL1";

std::string Sha256(std::string_view bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  EVP_DigestUpdate(ctx, bytes.data(), bytes.size());
  EVP_DigestFinal_ex(ctx, md, &len);
  EVP_MD_CTX_free(ctx);
  return std::string(reinterpret_cast<const char*>(md), len);
}

std::string Hex(std::string_view bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  for (unsigned char c : bytes) {
    out.push_back(kDigits[c >> 4]);
    out.push_back(kDigits[c & 15]);
  }
  return out;
}

template <typename T>
void Put(std::string& out, T value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof(T));
}
void PutString(std::string& out, std::string_view s) {
  Put<uint64_t>(out, s.size());
  out.append(s);
}

class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}
  template <typename T>
  bool Get(T* value) {
    if (bytes_.size() - pos_ < sizeof(T)) return false;
    std::memcpy(value, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  bool GetString(std::string* s) {
    uint64_t n = 0;
    if (!Get(&n) || bytes_.size() - pos_ < n) return false;
    s->assign(bytes_.data() + pos_, n);
    pos_ += n;
    return true;
  }
  bool GetVectors(std::vector<Eigen::Vector3f>* v, uint32_t n) {
    if ((bytes_.size() - pos_) / (3 * sizeof(float)) < n) return false;
    v->resize(n);
    for (uint32_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) Get(&(*v)[i][k]);
    }
    return true;
  }
  bool done() const { return pos_ == bytes_.size(); }

 private:
  std::string_view bytes_;
  size_t pos_ = 0;
};

}  // namespace

std::string ModelDigest(std::string_view mesh_bytes, MeshFormat format, double scale,
                        EstimatorKind estimator, double sampling_rel, int angle_bins) {
  std::string key = absl::StrCat("cell-perception-model v", kModelFormatVersion);
  Put<uint8_t>(key, static_cast<uint8_t>(format));
  PutString(key, mesh_bytes);
  Put<double>(key, scale);
  Put<uint8_t>(key, static_cast<uint8_t>(estimator));
  Put<double>(key, sampling_rel);
  Put<int32_t>(key, angle_bins);
  return Hex(Sha256(key));
}

std::string SerializeCachedModel(const CachedModel& m) {
  std::string out(kMagic);
  Put<uint32_t>(out, kModelFormatVersion);
  PutString(out, m.digest);
  Put<uint32_t>(out, static_cast<uint32_t>(m.points.size()));
  for (const Eigen::Vector3f& p : m.points.points) {
    for (int k = 0; k < 3; ++k) Put<float>(out, p[k]);
  }
  for (const Eigen::Vector3f& n : m.points.normals) {
    for (int k = 0; k < 3; ++k) Put<float>(out, n[k]);
  }
  Put<double>(out, m.diameter);
  for (int k = 0; k < 3; ++k) Put<double>(out, m.centroid_P[k]);
  Put<uint32_t>(out, static_cast<uint32_t>(m.symmetries.size()));
  for (const Eigen::Isometry3d& X : m.symmetries) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) Put<double>(out, X.matrix()(r, c));
    }
  }
  PutString(out, m.estimator_blob);
  out += Sha256(out);
  return out;
}

absl::StatusOr<CachedModel> ParseCachedModel(std::string_view bytes) {
  constexpr size_t kHash = 32;
  if (bytes.size() < kMagic.size() + kHash || bytes.substr(0, kMagic.size()) != kMagic) {
    return absl::DataLossError("model cache: no CELLMDL1 header");
  }
  const std::string_view body = bytes.substr(0, bytes.size() - kHash);
  if (Sha256(body) != bytes.substr(body.size())) {
    return absl::DataLossError("model cache: checksum mismatch (corrupted file)");
  }
  Reader in(body.substr(kMagic.size()));
  CachedModel m;
  uint32_t version = 0, n = 0, symmetries = 0;
  if (!in.Get(&version) || version != kModelFormatVersion) {
    return absl::DataLossError(
        absl::StrCat("model cache: version ", version, ", expected ", kModelFormatVersion));
  }
  const bool ok = in.GetString(&m.digest) && in.Get(&n) && in.GetVectors(&m.points.points, n) &&
                  in.GetVectors(&m.points.normals, n) && in.Get(&m.diameter) &&
                  in.Get(&m.centroid_P.x()) && in.Get(&m.centroid_P.y()) &&
                  in.Get(&m.centroid_P.z()) && in.Get(&symmetries) && symmetries < 100000;
  if (!ok) return absl::DataLossError("model cache: truncated");
  for (uint32_t i = 0; i < symmetries; ++i) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) {
        if (!in.Get(&X.matrix()(r, c))) return absl::DataLossError("model cache: truncated");
      }
    }
    m.symmetries.push_back(X);
  }
  if (!in.GetString(&m.estimator_blob) || !in.done()) {
    return absl::DataLossError("model cache: truncated or trailing bytes");
  }
  return m;
}

absl::StatusOr<std::string> ReadWholeFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return absl::NotFoundError(absl::StrCat("cannot open '", path, "'"));
  std::ostringstream s;
  s << f.rdbuf();
  if (f.bad()) return absl::DataLossError(absl::StrCat("reading '", path, "' failed"));
  return s.str();
}

absl::Status WriteFileAtomically(const std::string& path, std::string_view bytes) {
  static std::atomic<uint64_t> counter{0};
  const std::string tmp = absl::StrCat(path, ".tmp.", ::getpid(), ".", counter++);
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return absl::PermissionDeniedError(absl::StrCat("cannot write '", tmp, "'"));
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    f.close();
    if (!f) {
      std::remove(tmp.c_str());
      return absl::DataLossError(absl::StrCat("writing '", tmp, "' failed"));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    return absl::PermissionDeniedError(
        absl::StrCat("cannot rename '", tmp, "' to '", path, "': ", ec.message()));
  }
  return absl::OkStatus();
}

}  // namespace cell::perception::internal
