#pragma once
// Little helpers for versioned binary files with a trailing checksum (checkpoints): values
// are appended to a byte buffer, the file is written atomically (temporary file, fsync,
// rename), and a reader refuses a file whose checksum, magic or length is wrong.
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace centridem::io {

// FNV-1a, 64 bit: enough to catch truncation and flipped bytes, not an adversary.
std::uint64_t fnv1a(const void* data, std::size_t size);

// Writes size bytes to `file` atomically: a temporary file beside it, written in full and
// synced, then renamed over it (with keep_previous, the old one first also named file.prev:
// `file` exists at every moment, so a process killed while writing leaves a file to go on from).
// On any failure (a full disk, say) the temporary is removed, the old file left as it was,
// and std::runtime_error says what happened.
void write_bytes_atomic(const std::filesystem::path& file, const char* data, std::size_t size, bool keep_previous);

class BinaryWriter {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const char*>(&v);
    bytes_.insert(bytes_.end(), p, p + sizeof(T));
  }
  template <class T>
  void put_vector(const std::vector<T>& v) {
    put<std::uint64_t>(v.size());
    const auto* p = reinterpret_cast<const char*>(v.data());
    bytes_.insert(bytes_.end(), p, p + v.size() * sizeof(T));
  }
  void put_string(const std::string& s) { put_vector(std::vector<char>(s.begin(), s.end())); }
  // The payload so far (what another process receives, say).
  const std::vector<char>& bytes() const { return bytes_; }
  // Writes magic + payload + checksum to `file` atomically, keeping the previous file as
  // `file.prev`.
  void write(const std::filesystem::path& file, const char (&magic)[9]) const;

 private:
  std::vector<char> bytes_;
};

class BinaryReader {
 public:
  // Reads and verifies a file written by BinaryWriter::write; throws std::runtime_error
  // naming the file and what is wrong.
  BinaryReader(const std::filesystem::path& file, const char (&magic)[9]);
  // The same for a file of any of `magics`, 8 characters each: the current format and the
  // older ones its reader still understands. version() is the index of the file's magic.
  BinaryReader(const std::filesystem::path& file, std::initializer_list<std::string_view> magics);
  // Over bytes made by a BinaryWriter and received whole (no magic, no checksum).
  explicit BinaryReader(std::vector<char> bytes) : file_("(received bytes)"), bytes_(std::move(bytes)) {}
  std::size_t version() const { return version_; }
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    T v;
    take(&v, sizeof(T));
    return v;
  }
  template <class T>
  std::vector<T> get_vector() {
    const auto n = get<std::uint64_t>();
    if (n > (bytes_.size() - pos_) / sizeof(T)) fail("a length runs past the end");
    std::vector<T> v(n);
    take(v.data(), n * sizeof(T));
    return v;
  }
  std::string get_string() {
    const auto v = get_vector<char>();
    return {v.begin(), v.end()};
  }
  bool at_end() const { return pos_ == bytes_.size(); }

 private:
  void take(void* out, std::size_t n) {
    if (n > bytes_.size() - pos_) fail("truncated");
    if (n == 0) return;  // an empty vector's data() may be null, which memcpy must not get
    std::memcpy(out, bytes_.data() + pos_, n);
    pos_ += n;
  }
  [[noreturn]] void fail(const std::string& what) const;

  std::filesystem::path file_;
  std::vector<char> bytes_;
  std::size_t pos_ = 0;
  std::size_t version_ = 0;
};

}  // namespace centridem::io
