#include "vibrobed/experiment/atomic_output.hpp"

#include <fcntl.h>
#include <fmt/core.h>
#include <stdio.h>  // renameat2 (glibc >= 2.28)
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>

namespace fs = std::filesystem;

namespace vibrobed::experiment {

namespace {

fs::path normal(const fs::path& p) {
  fs::path n = fs::absolute(p).lexically_normal();
  if (n.filename().empty()) n = n.parent_path();  // "out/" -> "out"
  return n;
}

void fail(const std::string& what, const fs::path& p, int err) {
  throw std::runtime_error(fmt::format("{} '{}': {}", what, p.string(), std::strerror(err)));
}

void rename_or_fail(const fs::path& from, const fs::path& to) {
  if (::rename(from.c_str(), to.c_str()) != 0) fail("cannot rename into", to, errno);
}

}  // namespace

fs::path make_temp_sibling(const fs::path& target) {
  const fs::path t = normal(target);
  std::error_code ec;
  fs::create_directories(t.parent_path(), ec);
  if (ec) fail("cannot create", t.parent_path(), ec.value());
  const fs::path tmp =
      t.parent_path() / (t.filename().string() + ".tmp-" + std::to_string(::getpid()));
  fs::remove_all(tmp, ec);
  if (!fs::create_directory(tmp, ec) || ec) fail("cannot create", tmp, ec ? ec.value() : EEXIST);
  return tmp;
}

void publish_folder(const fs::path& staged, const fs::path& target,
                    const std::set<std::string>& own_names, const std::string& last) {
  const fs::path t = normal(target);
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(t, ec);
  if (!fs::exists(st)) {
    rename_or_fail(staged, t);
    return;
  }
  if (!fs::is_directory(st))
    throw std::runtime_error(fmt::format("'{}' exists and is not a folder", t.string()));
  bool only_own = true;
  for (const auto& e : fs::directory_iterator(t, ec))
    if (!own_names.count(e.path().filename().string()) || !e.is_regular_file()) only_own = false;
  if (ec) fail("cannot list", t, ec.value());
  if (only_own) {
    if (::renameat2(AT_FDCWD, staged.c_str(), AT_FDCWD, t.c_str(), RENAME_EXCHANGE) == 0) {
      fs::remove_all(staged, ec);  // now the old results
      return;
    }
    if (errno != EINVAL && errno != ENOSYS) fail("cannot exchange into", t, errno);
  }
  // Per file, `last` last (a file system without RENAME_EXCHANGE, or a folder shared with
  // other files).
  for (const auto& e : fs::directory_iterator(staged))
    if (e.path().filename() != last) rename_or_fail(e.path(), t / e.path().filename());
  if (!last.empty() && fs::exists(staged / last)) rename_or_fail(staged / last, t / last);
  fs::remove_all(staged, ec);
}

}  // namespace vibrobed::experiment
