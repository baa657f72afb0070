#include "rl/bundle.hpp"

#include <cstring>

#include "core/error.hpp"
#include "core/files.hpp"
#include "core/hash.hpp"

namespace coadm::rl {

namespace {

constexpr char kMagic[8] = {'C', 'O', 'A', 'D', 'M', 'B', 'N', 'D'};
constexpr uint32_t kVersion = 1;

template <typename T>
void put(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}

class Reader {
 public:
  Reader(const std::string& s, const std::string& origin) : s_(s), origin_(origin) {}
  template <typename T>
  T get(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, s_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string bytes(uint64_t n, const char* what) {
    need(n, what);
    std::string r = s_.substr(pos_, n);
    pos_ += n;
    return r;
  }
  bool at_end() const { return pos_ == s_.size(); }

 private:
  void need(uint64_t n, const char* what) {
    if (s_.size() - pos_ < n) {
      throw UserError(origin_ + ": truncated COADM bundle (while reading " + what + ")");
    }
  }
  const std::string& s_;
  const std::string& origin_;
  size_t pos_ = 0;
};

}  // namespace

const std::string& Bundle::at(const std::string& name, const std::string& origin) const {
  auto it = sections.find(name);
  if (it == sections.end()) {
    throw UserError(origin + ": " + kind + " file has no '" + name + "' section");
  }
  return it->second;
}

// The bundle's bytes in order, to `emit` piece by piece: a checkpoint's
// sections (gigabytes with the pools) are never copied into one string.
template <class Emit>
void emit_bundle(const Bundle& b, Emit&& emit) {
  std::string head(kMagic, sizeof(kMagic));
  put<uint32_t>(head, kVersion);
  put<uint32_t>(head, static_cast<uint32_t>(b.kind.size()));
  head += b.kind;
  put<uint32_t>(head, static_cast<uint32_t>(b.sections.size()));
  emit(head.data(), head.size());
  for (const auto& [name, data] : b.sections) {
    std::string pre;
    put<uint32_t>(pre, static_cast<uint32_t>(name.size()));
    pre += name;
    put<uint64_t>(pre, data.size());
    emit(pre.data(), pre.size());
    emit(data.data(), data.size());
    std::string post;
    put<uint64_t>(post, fnv1a(data));
    emit(post.data(), post.size());
  }
}

std::string Bundle::serialize() const {
  size_t total = sizeof(kMagic) + 12 + kind.size();
  for (const auto& [name, data] : sections) total += 20 + name.size() + data.size();
  std::string out;
  out.reserve(total);
  emit_bundle(*this, [&out](const char* p, size_t n) { out.append(p, n); });
  return out;
}

Bundle Bundle::parse(const std::string& bytes, const std::string& origin) {
  if (bytes.size() < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    throw UserError(origin + ": not a COADM file (bad magic); expected an actor or checkpoint "
                    "written by coadm train");
  }
  Reader r(bytes, origin);
  r.bytes(sizeof(kMagic), "magic");
  const auto version = r.get<uint32_t>("version");
  if (version != kVersion) {
    throw UserError(origin + ": COADM file format version " + std::to_string(version) +
                    ", this build reads version " + std::to_string(kVersion));
  }
  Bundle b;
  b.kind = r.bytes(r.get<uint32_t>("kind length"), "kind");
  const auto count = r.get<uint32_t>("section count");
  for (uint32_t i = 0; i < count; ++i) {
    std::string name = r.bytes(r.get<uint32_t>("section name length"), "section name");
    std::string data = r.bytes(r.get<uint64_t>("section length"), "section data");
    if (r.get<uint64_t>("section checksum") != fnv1a(data)) {
      throw UserError(origin + ": section '" + name + "' is corrupted (checksum mismatch)");
    }
    b.sections.emplace(std::move(name), std::move(data));
  }
  if (!r.at_end()) throw UserError(origin + ": trailing bytes after the last section");
  return b;
}

void Bundle::write(const std::filesystem::path& path) const {
  write_file_atomic(
      path,
      [&](std::ostream& os) {
        emit_bundle(*this, [&os](const char* p, size_t n) { os.write(p, static_cast<std::streamsize>(n)); });
      },
      /*binary=*/true, /*durable=*/true);  // actor files and checkpoints
}

Bundle Bundle::read(const std::filesystem::path& path, const std::string& expect_kind) {
  Bundle b = parse(read_file(path), path.string());
  if (!expect_kind.empty() && b.kind != expect_kind) {
    throw UserError(path.string() + ": is a '" + b.kind + "' file, expected '" + expect_kind + "'");
  }
  return b;
}

}  // namespace coadm::rl
