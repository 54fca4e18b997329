// A main for a fuzz target without libFuzzer (CTest fuzz_smoke_<target>, any compiler; docs/architecture.md
// "Reliability"): runs LLVMFuzzerTestOneInput on every seed file as it is, then on a fixed number of deterministic
// mutations of them (bit flips, byte inserts and deletes, truncation, splices of two seeds, numbers replaced by
// tokens such as 1e308, nan, -0, huge counts and long strings, binary fields set to extreme integers). A crash, an
// abort or an exception that leaves the target (one it does not expect) is a finding: the input is written to
// ./smoke-finding-<target> and the exit status is 1 (a signal ends the process as the signal would).
//   fuzz_smoke_<target> [--mutations N] [--rng-seed S] [--max-len BYTES] SEED_FILE...
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

using Bytes = std::vector<uint8_t>;

/// SplitMix64 (Steele, Lea & Flood 2014): the same sequence with every compiler and library.
struct Rng {
  uint64_t s;
  uint64_t next() {
    uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  size_t below(size_t n) { return n == 0 ? 0 : size_t(next() % n); }
};

/// Numbers put in place of a number: extremes, non-finite values, huge counts, integer limits.
const std::vector<std::string>& number_tokens() {
  static const std::vector<std::string> t = {
      "1e308", "-1e308", "1e309", "4.9e-324", "1e-300", "nan", "-nan", "inf", "-inf", "-0", "-0.0", "0", "-1",
      "2147483647", "2147483648", "-2147483649", "4294967296", "3e9", "1e12", "1e17", "1000000000000000000",
      "9223372036854775807", "9223372036854775808", "18446744073709551616", "99999999999999999999999999",
      "0x7fffffff", "1_000", "1.", ".5", "1e", "--1", std::string(300, '9')};
  return t;
}

/// Tokens inserted anywhere: the numbers above, syntax, strings, binary bytes.
const std::vector<std::string>& tokens() {
  static const std::vector<std::string> t = [] {
    std::vector<std::string> v = number_tokens();
    for (const char* s : {"1979-05-27T07:32:00Z", "true", "\"false\"", "\"\"", "\"", "'", "[", "]", "[[", "]]", "{",
                          "}", "=", ",", ".", "#", "\n", "\r\n", "\t", "\\", "\\u0000", "\xff\xfe", "ITEM: ATOMS",
                          "ITEM: NUMBER OF ATOMS\n1000000000000000000\n"})
      v.emplace_back(s);
    v.emplace_back(1, '\0');
    v.emplace_back(5000, 'x');
    v.emplace_back(200, '[');
    return v;
  }();
  return t;
}

bool is_number_char(uint8_t c) { return (c >= '0' && c <= '9') || c == '.' || c == '-' || c == '+' || c == 'e'; }

void mutate_once(Bytes& b, const std::vector<Bytes>& seeds, Rng& rng) {
  const auto& tok = tokens();
  // Headers (counts, sizes, versions) sit at the start of a file: half the placed mutations land in its first
  // 512 bytes.
  const auto place = [&](size_t n) { return rng.below(2) ? rng.below(std::min<size_t>(n, 512)) : rng.below(n); };
  switch (rng.below(12)) {
    case 0:
    case 1:  // flip 1 to 8 bits
      for (size_t k = 0, n = 1 + rng.below(8); k < n && !b.empty(); ++k) b[place(b.size())] ^= 1u << rng.below(8);
      break;
    case 2: {  // insert 1 to 16 random bytes
      const size_t at = place(b.size() + 1);
      for (size_t k = 0, n = 1 + rng.below(16); k < n; ++k) b.insert(b.begin() + at, uint8_t(rng.next()));
      break;
    }
    case 3: {  // delete a range of up to 64 bytes
      if (b.empty()) break;
      const size_t at = place(b.size());
      b.erase(b.begin() + at, b.begin() + std::min(b.size(), at + 1 + rng.below(64)));
      break;
    }
    case 4:  // truncate
      b.resize(rng.below(b.size() + 1));
      break;
    case 5:
    case 6:
    case 7: {  // replace the first number from a random place on by an extreme number
      if (b.empty()) break;
      size_t at = place(b.size());
      while (at < b.size() && !(b[at] >= '0' && b[at] <= '9')) ++at;
      if (at == b.size()) break;
      size_t lo = at, hi = at;
      while (lo > 0 && is_number_char(b[lo - 1])) --lo;
      while (hi < b.size() && is_number_char(b[hi])) ++hi;
      const std::string& t = number_tokens()[rng.below(number_tokens().size())];
      b.erase(b.begin() + lo, b.begin() + hi);
      b.insert(b.begin() + lo, t.begin(), t.end());
      break;
    }
    case 8: {  // insert a token
      const std::string& t = tok[rng.below(tok.size())];
      b.insert(b.begin() + place(b.size() + 1), t.begin(), t.end());
      break;
    }
    case 9: {  // copy a chunk of up to 256 bytes to another place
      if (b.empty()) break;
      const size_t from = rng.below(b.size());
      const Bytes chunk(b.begin() + from, b.begin() + std::min(b.size(), from + 1 + rng.below(256)));
      b.insert(b.begin() + rng.below(b.size() + 1), chunk.begin(), chunk.end());
      break;
    }
    case 10: {  // splice: this input's head, another seed's tail
      const Bytes& other = seeds[rng.below(seeds.size())];
      const size_t cut = rng.below(b.size() + 1), from = rng.below(other.size() + 1);
      b.resize(cut);
      b.insert(b.end(), other.begin() + from, other.end());
      break;
    }
    default: {  // overwrite a 1-, 2-, 4- or 8-byte field with an extreme integer (binary formats)
      static const uint64_t values[] = {0, 1, 0x7f, 0x80, 0xff, 0x7fff, 0xffff, 0x7fffffff, 0x80000000,
                                        0xffffffff, 0x7fffffffffffffffULL, 0x8000000000000000ULL, ~0ULL};
      const size_t width = size_t(1) << rng.below(4);
      if (b.size() < width) break;
      const uint64_t v = values[rng.below(std::size(values))];
      std::memcpy(b.data() + place(b.size() - width + 1), &v, width);
      break;
    }
  }
}

// What is running, for the report of a finding (read by the signal handler, so fixed buffers).
char g_what[512] = "";
char g_finding_path[512] = "";
const Bytes* g_input = nullptr;

void write_finding() {
  if (!g_input) return;
  const int fd = ::open(g_finding_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) return;
  for (size_t done = 0; done < g_input->size();) {
    const ssize_t n = ::write(fd, g_input->data() + done, g_input->size() - done);
    if (n <= 0) break;
    done += size_t(n);
  }
  ::close(fd);
}

void on_fatal_signal(int sig) {
  const char head[] = "fuzz smoke: fatal signal on ";
  (void)!::write(2, head, sizeof head - 1);
  (void)!::write(2, g_what, std::strlen(g_what));
  (void)!::write(2, "\n", 1);
  write_finding();
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

bool run_one(const Bytes& input, const std::string& what) {
  std::snprintf(g_what, sizeof g_what, "%s", what.c_str());
  g_input = &input;
  std::string error;
  try {
    LLVMFuzzerTestOneInput(input.data(), input.size());
    return true;
  } catch (const std::exception& e) {
    error = std::string(e.what()).substr(0, 400);
  } catch (...) {
    error = "an exception not derived from std::exception";
  }
  std::fprintf(stderr, "fuzz smoke: %s let through an exception it does not expect: %s\n", what.c_str(),
               error.c_str());
  write_finding();
  std::fprintf(stderr, "fuzz smoke: input written to %s\n", g_finding_path);
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  long mutations = 1000, max_len = 1 << 20;
  uint64_t rng_seed = 1;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--mutations" && i + 1 < argc) {
      mutations = std::strtol(argv[++i], nullptr, 10);
    } else if (a == "--max-len" && i + 1 < argc) {
      max_len = std::strtol(argv[++i], nullptr, 10);
    } else if (a == "--rng-seed" && i + 1 < argc) {
      rng_seed = std::strtoull(argv[++i], nullptr, 10);
    } else {
      files.push_back(a);
    }
  }
  std::string target = argv[0];
  target = target.substr(target.find_last_of('/') + 1);
  std::snprintf(g_finding_path, sizeof g_finding_path, "smoke-finding-%s", target.c_str());
  std::vector<Bytes> seeds;
  for (const std::string& f : files) {
    std::ifstream in(f, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "fuzz smoke: cannot read seed %s\n", f.c_str());
      return 2;
    }
    seeds.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  if (seeds.empty()) {
    std::fprintf(stderr, "usage: %s [--mutations N] [--rng-seed S] [--max-len BYTES] SEED_FILE...\n", argv[0]);
    return 2;
  }
  // A parser that allocates without bound gets bad_alloc (a finding) instead of the machine's memory.
  rlimit as{};
  if (getrlimit(RLIMIT_AS, &as) == 0 && (as.rlim_cur == RLIM_INFINITY || as.rlim_cur > (rlim_t(4) << 30))) {
    as.rlim_cur = rlim_t(4) << 30;
    setrlimit(RLIMIT_AS, &as);
  }
  for (int sig : {SIGSEGV, SIGABRT, SIGFPE, SIGBUS, SIGILL}) ::signal(sig, on_fatal_signal);

  for (size_t i = 0; i < seeds.size(); ++i)
    if (!run_one(seeds[i], "seed " + files[i])) return 1;
  Rng rng{rng_seed};
  for (long m = 0; m < mutations; ++m) {
    const size_t s = size_t(m) % seeds.size();
    Bytes b = seeds[s];
    for (size_t k = 0, n = 1 + rng.below(4); k < n; ++k) mutate_once(b, seeds, rng);
    if (long(b.size()) > max_len) b.resize(size_t(max_len));
    if (!run_one(b, "mutation " + std::to_string(m) + " of seed " + files[s])) return 1;
  }
  std::printf("%s: %zu seeds and %ld mutations (rng seed %llu), no findings\n", target.c_str(), seeds.size(),
              mutations, static_cast<unsigned long long>(rng_seed));
  return 0;
}
