#include "centridem/io/binary.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <iterator>

namespace centridem::io {

std::uint64_t fnv1a(const void* data, std::size_t size) {
  std::uint64_t h = 1469598103934665603ull;
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

void BinaryWriter::write(const std::filesystem::path& file, const char (&magic)[9]) const {
  std::vector<char> out(magic, magic + 8);
  out.insert(out.end(), bytes_.begin(), bytes_.end());
  const std::uint64_t sum = fnv1a(out.data(), out.size());
  const auto* s = reinterpret_cast<const char*>(&sum);
  out.insert(out.end(), s, s + sizeof sum);

  write_bytes_atomic(file, out.data(), out.size(), true);
}

void write_bytes_atomic(const std::filesystem::path& file, const char* data, std::size_t size, bool keep_previous) {
  const std::filesystem::path tmp = file.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw std::runtime_error("cannot create " + tmp.string() + ": " + std::strerror(errno));
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, data + done, size - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      std::filesystem::remove(tmp);
      throw std::runtime_error("cannot write " + file.string() + ": " + why + " (disk full?); the previous file is kept");
    }
    done += static_cast<std::size_t>(n);
  }
  // The data must be on disk before the rename makes it the file.
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string why = std::strerror(errno);
    std::filesystem::remove(tmp);
    throw std::runtime_error("cannot flush " + file.string() + ": " + why + "; the previous file is kept");
  }
  if (keep_previous && std::filesystem::exists(file)) {
    // The old file becomes file.prev by a second name (a copy where the filesystem has no hard
    // links), not by a rename: then `file` is never missing, wherever a kill strikes.
    const std::filesystem::path previous = file.string() + ".prev", named = previous.string() + ".tmp";
    std::error_code linked;
    std::filesystem::remove(named);
    std::filesystem::create_hard_link(file, named, linked);
    if (linked) std::filesystem::copy_file(file, named, std::filesystem::copy_options::overwrite_existing);
    std::filesystem::rename(named, previous);
  }
  std::filesystem::rename(tmp, file);
}

BinaryReader::BinaryReader(const std::filesystem::path& file, const char (&magic)[9])
    : BinaryReader(file, {std::string_view(magic, 8)}) {}

BinaryReader::BinaryReader(const std::filesystem::path& file, std::initializer_list<std::string_view> magics)
    : file_(file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail("cannot be read");
  bytes_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  if (bytes_.size() < 16) fail("truncated");
  std::uint64_t sum;
  std::memcpy(&sum, bytes_.data() + bytes_.size() - 8, 8);
  const std::string_view head(bytes_.data(), 8);
  version_ = magics.size();
  for (std::size_t k = 0; k < magics.size(); ++k)
    if (magics.begin()[k] == head) version_ = k;
  if (version_ == magics.size()) fail("is not a file of this kind or version");
  if (fnv1a(bytes_.data(), bytes_.size() - 8) != sum) fail("is corrupt (checksum mismatch)");
  bytes_.resize(bytes_.size() - 8);
  pos_ = 8;
}

void BinaryReader::fail(const std::string& what) const { throw std::runtime_error(file_.string() + " " + what); }

}  // namespace centridem::io
