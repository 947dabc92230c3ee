#include "model_archive.hpp"

#include "iaplan/common/error.hpp"

#include <zlib.h>

#include <array>
#include <vector>

namespace iaplan::predict {
namespace {

constexpr std::uint32_t kEndOfCentralDirectory = 0x06054b50;
constexpr std::uint32_t kZip64EndOfCentralDirectory = 0x06064b50;
constexpr std::uint32_t kZip64Locator = 0x07064b50;
constexpr std::uint32_t kCentralEntry = 0x02014b50;
constexpr std::uint32_t kLocalHeader = 0x04034b50;
constexpr std::uint64_t kEndRecordBytes = 22;
constexpr std::uint64_t kCentralEntryBytes = 46;
constexpr std::uint64_t kLocalHeaderBytes = 30;
constexpr std::uint32_t kMax32 = 0xffffffffU;

/// Little-endian reads at checked offsets of the file's bytes.
class Bytes {
 public:
  explicit Bytes(const std::string& bytes)
      : data_(reinterpret_cast<const unsigned char*>(bytes.data())), size_(bytes.size()) {}
  std::uint64_t size() const { return size_; }
  /// True if [offset, offset + length) lies inside the file (no overflow: both are compared to the size).
  bool holds(std::uint64_t offset, std::uint64_t length) const { return offset <= size_ && length <= size_ - offset; }
  std::uint64_t read(std::uint64_t offset, int width) const {
    std::uint64_t v = 0;
    for (int i = width - 1; i >= 0; --i) {
      v = (v << 8) | data_[offset + static_cast<std::uint64_t>(i)];
    }
    return v;
  }
  const unsigned char* at(std::uint64_t offset) const { return data_ + offset; }
  /// The entry name for a message: printable ASCII, at most 80 characters.
  std::string name(std::uint64_t offset, std::uint64_t length) const {
    std::string out;
    for (std::uint64_t i = 0; i < length && out.size() < 80; ++i) {
      const unsigned char c = data_[offset + i];
      out += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '?';
    }
    return out;
  }

 private:
  const unsigned char* data_;
  std::uint64_t size_;
};

struct Directory {
  std::uint64_t entries = 0;
  std::uint64_t size = 0;
  std::uint64_t offset = 0;
  std::uint64_t end = 0;  ///< where the directory must end: the first end record
};

[[noreturn]] void unreadable(const std::string& name, const std::string& why) {
  throw InputError("model file '" + name + "' is not a readable model archive (truncated or not a model file): " + why);
}

[[noreturn]] void damaged(const std::string& name, const std::string& why) {
  throw InputError("model file '" + name + "' is damaged: " + why +
                   " (the file was cut short, modified or corrupted after it was written)");
}

Directory find_directory(const Bytes& b, const std::string& name) {
  if (b.size() < kEndRecordBytes) {
    unreadable(name, "only " + std::to_string(b.size()) + " bytes");
  }
  // 1. The end record: the last 22 bytes, or earlier by a comment of at most 65535 bytes.
  std::uint64_t eocd = b.size() - kEndRecordBytes;
  const std::uint64_t lowest = eocd > 65535 ? eocd - 65535 : 0;
  while (b.read(eocd, 4) != kEndOfCentralDirectory || eocd + kEndRecordBytes + b.read(eocd + 20, 2) != b.size()) {
    if (eocd == lowest) {
      unreadable(name, "no zip end-of-central-directory record at its end");
    }
    --eocd;
  }
  Directory d;
  d.entries = b.read(eocd + 10, 2);
  d.size = b.read(eocd + 12, 4);
  d.offset = b.read(eocd + 16, 4);
  d.end = eocd;
  // 2. Zip64: the 32-bit fields are saturated and the real values sit in the zip64 end record.
  if (d.entries == 0xffff || d.size == kMax32 || d.offset == kMax32) {
    if (eocd < 20 || b.read(eocd - 20, 4) != kZip64Locator) {
      damaged(name, "zip64 end record locator missing");
    }
    const std::uint64_t record = b.read(eocd - 12, 8);
    if (!b.holds(record, 56) || record + 56 > eocd - 20 || b.read(record, 4) != kZip64EndOfCentralDirectory) {
      damaged(name, "zip64 end record outside the file or malformed");
    }
    d.entries = b.read(record + 32, 8);
    d.size = b.read(record + 40, 8);
    d.offset = b.read(record + 48, 8);
    d.end = record;
  }
  if (d.offset > d.end || d.size > d.end - d.offset) {
    damaged(name, "the central directory lies outside the file");
  }
  if (d.entries == 0 || d.entries > d.size / kCentralEntryBytes) {
    damaged(name, "the central directory lists " + std::to_string(d.entries) + " entries in " + std::to_string(d.size) +
                      " bytes");
  }
  return d;
}

/// Replaces saturated 32-bit sizes and offset of a central entry by the zip64 extra field's values.
void apply_zip64_extra(const Bytes& b, std::uint64_t extra, std::uint64_t extra_length, std::uint64_t& usize,
                       std::uint64_t& csize, std::uint64_t& local, const std::string& name, const std::string& entry) {
  std::uint64_t pos = extra;
  const std::uint64_t end = extra + extra_length;
  while (pos + 4 <= end) {
    const std::uint64_t id = b.read(pos, 2);
    const std::uint64_t length = b.read(pos + 2, 2);
    if (length > end - pos - 4) {
      break;
    }
    if (id == 0x0001) {
      std::uint64_t field = pos + 4;
      for (std::uint64_t* value : {&usize, &csize, &local}) {
        if (*value == kMax32) {
          if (field + 8 > pos + 4 + length) {
            damaged(name, "entry '" + entry + "': zip64 extra field too short");
          }
          *value = b.read(field, 8);
          field += 8;
        }
      }
      return;
    }
    pos += 4 + length;
  }
  if (usize == kMax32 || csize == kMax32 || local == kMax32) {
    damaged(name, "entry '" + entry + "': zip64 sizes without a zip64 extra field");
  }
}

/// What follows a pickle opcode (protocols 0-5, the ones libtorch 1.13's unpickler knows).
enum class PickleArgument {
  kStop,      ///< STOP: the pickle ends
  kNone,      ///< no argument
  kFixed1,    ///< 1 byte
  kFixed2,    ///< 2 bytes
  kFixed4,    ///< 4 bytes
  kFixed8,    ///< 8 bytes
  kLine,      ///< a newline-terminated line
  kTwoLines,  ///< two lines (module and name)
  kLength1,   ///< a 1-byte length, then that many bytes
  kLength4,   ///< a 4-byte length, then that many bytes
  kLength8,   ///< an 8-byte length, then that many bytes
  kFrame,     ///< FRAME: an 8-byte length, then its opcodes (walked on)
  kUnknown,   ///< not an opcode libtorch knows
};

PickleArgument pickle_argument(unsigned char op) {
  switch (op) {
    case '.':
      return PickleArgument::kStop;
    case '(':
    case '0':
    case '1':
    case '2':
    case 'N':
    case 'Q':
    case 'R':
    case 'a':
    case 'b':
    case 'd':
    case '}':
    case 'e':
    case 'l':
    case ']':
    case 'o':
    case 's':
    case 't':
    case ')':
    case 'u':
    case 0x81:
    case 0x85:
    case 0x86:
    case 0x87:
    case 0x88:
    case 0x89:
    case 0x8f:
    case 0x90:
    case 0x91:
    case 0x92:
    case 0x93:
    case 0x94:
      return PickleArgument::kNone;
    case 'K':
    case 'h':
    case 'q':
    case 0x80:
    case 0x82:
      return PickleArgument::kFixed1;
    case 'M':
    case 0x83:
      return PickleArgument::kFixed2;
    case 'J':
    case 'j':
    case 'r':
    case 0x84:
      return PickleArgument::kFixed4;
    case 'G':
      return PickleArgument::kFixed8;
    case 'F':
    case 'I':
    case 'L':
    case 'P':
    case 'S':
    case 'V':
    case 'g':
    case 'p':
      return PickleArgument::kLine;
    case 'c':
    case 'i':
      return PickleArgument::kTwoLines;
    case 'U':
    case 'C':
    case 0x8c:
    case 0x8a:
      return PickleArgument::kLength1;
    case 'T':
    case 'X':
    case 'B':
    case 0x8b:
      return PickleArgument::kLength4;
    case 0x8d:
    case 0x8e:
    case 0x96:
      return PickleArgument::kLength8;
    case 0x95:
      return PickleArgument::kFrame;
    default:
      return PickleArgument::kUnknown;
  }
}

/// Walks the opcodes of a pickle (the metadata entries libtorch unpickles: data.pkl, constants.pkl,
/// *.debug_pkl) and checks that every length it declares fits in the entry. libtorch 1.13's unpickler
/// resizes a string to a declared length (up to 2^32 − 1, or 2^64 − 1 for the 8-byte forms) before it
/// reads the bytes, so a crafted file makes it touch gigabytes before it fails (tests/fuzz found it).
/// Opcodes libtorch does not know are rejected here as they would be there.
void check_pickle(const Bytes& b, std::uint64_t begin, std::uint64_t size, const std::string& name,
                  const std::string& entry) {
  const std::uint64_t end = begin + size;
  std::uint64_t pos = begin;
  const auto fail = [&](const std::string& why) {
    damaged(name, "entry '" + entry + "': " + why + " at byte " + std::to_string(pos - begin));
  };
  const auto skip = [&](std::uint64_t n) {
    if (n > end - pos)
      fail("pickle data declares " + std::to_string(n) + " bytes, " + std::to_string(end - pos) + " remain");
    pos += n;
  };
  const auto skip_line = [&] {
    while (pos < end && b.read(pos, 1) != '\n') ++pos;
    if (pos == end) fail("unterminated pickle line");
    ++pos;
  };
  const auto length = [&](int width) {
    skip(static_cast<std::uint64_t>(width));
    return b.read(pos - static_cast<std::uint64_t>(width), width);
  };
  while (pos < end) {
    const auto op = static_cast<unsigned char>(b.read(pos, 1));
    ++pos;
    switch (pickle_argument(op)) {
      case PickleArgument::kStop:
        return;
      case PickleArgument::kNone:
        break;
      case PickleArgument::kFixed1:
        skip(1);
        break;
      case PickleArgument::kFixed2:
        skip(2);
        break;
      case PickleArgument::kFixed4:
        skip(4);
        break;
      case PickleArgument::kFixed8:
        skip(8);
        break;
      case PickleArgument::kLine:
        skip_line();
        break;
      case PickleArgument::kTwoLines:
        skip_line();
        skip_line();
        break;
      case PickleArgument::kLength1:
        skip(length(1));
        break;
      case PickleArgument::kLength4:
        skip(length(4));
        break;
      case PickleArgument::kLength8:
        skip(length(8));
        break;
      case PickleArgument::kFrame:
        length(8);
        break;
      case PickleArgument::kUnknown:
        --pos;
        fail("unknown pickle opcode " + std::to_string(op));
    }
  }
  fail("pickle without STOP");
}

/// Inflates a deflated entry (raw deflate) in 64 KB steps, without keeping the output, and checks its size
/// and CRC-32. libtorch inflates its TorchScript code entries with CRC checks compiled out.
void check_deflated(const Bytes& b, std::uint64_t data, std::uint64_t csize, std::uint64_t usize, std::uint32_t crc,
                    const std::string& name, const std::string& entry) {
  // libtorch deflates only its TorchScript code, a few kB per entry: a larger claim is a zip bomb or damage.
  constexpr std::uint64_t kMaxInflated = 16U << 20;
  if (usize > kMaxInflated || csize > kMaxInflated + 65536) {
    damaged(name, "entry '" + entry + "' declares " + std::to_string(usize) +
                      " bytes uncompressed (code entries of a model file are a few kB)");
  }
  z_stream z{};
  if (inflateInit2(&z, -MAX_WBITS) != Z_OK) {
    throw InputError("model file '" + name + "': zlib cannot start inflating");
  }
  std::vector<unsigned char> out(std::size_t{64} * 1024);
  z.next_in = const_cast<Bytef*>(b.at(data));  // zlib's API is not const-correct; it does not write here
  z.avail_in = static_cast<uInt>(csize);       // bounded above: fits
  std::uint64_t total = 0;
  uLong actual = ::crc32(0L, Z_NULL, 0);
  int status = Z_OK;
  while (status == Z_OK) {
    z.next_out = out.data();
    z.avail_out = static_cast<uInt>(out.size());
    status = inflate(&z, Z_NO_FLUSH);
    const std::uint64_t produced = out.size() - z.avail_out;
    total += produced;
    if (total > usize) {
      break;
    }
    actual = ::crc32(actual, out.data(), static_cast<uInt>(produced));
    if (status == Z_BUF_ERROR && z.avail_in == 0) {
      break;  // input ended before the stream did
    }
  }
  inflateEnd(&z);
  if (status != Z_STREAM_END || total != usize) {
    damaged(name, "entry '" + entry + "' does not inflate to its declared " + std::to_string(usize) + " bytes");
  }
  if (actual != crc) {
    damaged(name, "entry '" + entry + "' fails its CRC-32 check");
  }
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

std::uint32_t crc32(const unsigned char* data, std::size_t size) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) {
        c = (c & 1U) != 0 ? 0xedb88320U ^ (c >> 1) : c >> 1;
      }
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t crc = 0xffffffffU;
  for (std::size_t i = 0; i < size; ++i) {
    crc = table[(crc ^ data[i]) & 0xffU] ^ (crc >> 8);
  }
  return crc ^ 0xffffffffU;
}

void check_model_container(const std::string& bytes, const std::string& name) {
  const Bytes b(bytes);
  const Directory d = find_directory(b, name);
  std::uint64_t pos = d.offset;
  const std::uint64_t directory_end = d.offset + d.size;
  for (std::uint64_t i = 0; i < d.entries; ++i) {
    // 1. The central entry and its name, inside the directory.
    if (pos + kCentralEntryBytes > directory_end || b.read(pos, 4) != kCentralEntry) {
      damaged(name, "central directory entry " + std::to_string(i) + " is malformed");
    }
    const std::uint64_t flags = b.read(pos + 8, 2);
    const std::uint64_t method = b.read(pos + 10, 2);
    const auto crc = static_cast<std::uint32_t>(b.read(pos + 16, 4));
    std::uint64_t csize = b.read(pos + 20, 4);
    std::uint64_t usize = b.read(pos + 24, 4);
    const std::uint64_t name_length = b.read(pos + 28, 2);
    const std::uint64_t extra_length = b.read(pos + 30, 2);
    const std::uint64_t comment_length = b.read(pos + 32, 2);
    std::uint64_t local = b.read(pos + 42, 4);
    const std::uint64_t entry_bytes = kCentralEntryBytes + name_length + extra_length + comment_length;
    if (entry_bytes > directory_end - pos) {
      damaged(name, "central directory entry " + std::to_string(i) + " runs past the directory");
    }
    const std::string entry = b.name(pos + kCentralEntryBytes, name_length);
    apply_zip64_extra(b, pos + kCentralEntryBytes + name_length, extra_length, usize, csize, local, name, entry);
    if ((flags & 1U) != 0) {
      damaged(name, "entry '" + entry + "' is encrypted");
    }
    // 2. The local header and the data, before the directory.
    if (!b.holds(local, kLocalHeaderBytes) || local + kLocalHeaderBytes > d.offset ||
        b.read(local, 4) != kLocalHeader) {
      damaged(name, "entry '" + entry + "': local header missing or outside the file");
    }
    const std::uint64_t data = local + kLocalHeaderBytes + b.read(local + 26, 2) + b.read(local + 28, 2);
    if (data > d.offset || csize > d.offset - data) {
      damaged(name, "entry '" + entry + "': data runs past the end of the entries");
    }
    // 3. Stored entries: the CRC-32 (deflated ones are inflated and checked by libtorch).
    if (method == 0) {
      if (csize != usize) {
        damaged(name, "entry '" + entry + "': stored with different compressed and uncompressed sizes");
      }
      if (crc32(b.at(data), static_cast<std::size_t>(csize)) != crc) {
        damaged(name, "entry '" + entry + "' fails its CRC-32 check");
      }
      if (ends_with(entry, ".pkl") || ends_with(entry, ".debug_pkl")) {
        check_pickle(b, data, csize, name, entry);
      }
    } else if (method == 8) {
      check_deflated(b, data, csize, usize, crc, name, entry);
    } else {
      damaged(name, "entry '" + entry + "' uses compression method " + std::to_string(method) +
                        " (model files store or deflate their entries)");
    }
    pos += entry_bytes;
  }
}

}  // namespace iaplan::predict
