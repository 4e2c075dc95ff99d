#include "vibrobed/experiment/manifest.hpp"

#include <fcntl.h>
#include <fmt/core.h>
#include <openssl/evp.h>
#include <sys/file.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "vibrobed/experiment/io_fault.hpp"

namespace fs = std::filesystem;

namespace vibrobed::experiment {

std::string sha256_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open for its checksum", path.string()));
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("SHA-256: libcrypto could not start a digest");
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    if (in.gcount() > 0) EVP_DigestUpdate(ctx.get(), buf, static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad())
    throw std::runtime_error(fmt::format("{}: read error during its checksum", path.string()));
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_DigestFinal_ex(ctx.get(), md, &n);
  std::string hex;
  for (unsigned int i = 0; i < n; ++i) hex += fmt::format("{:02x}", md[i]);
  return hex;
}

namespace {

// Scene YAML flattened to "section.key" -> scalar text, to name the keys that differ.
void flatten(const YAML::Node& node, const std::string& prefix,
             std::map<std::string, std::string>& out) {
  if (node.IsMap()) {
    for (const auto& kv : node)
      flatten(
          kv.second,
          prefix.empty() ? kv.first.as<std::string>() : prefix + "." + kv.first.as<std::string>(),
          out);
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i)
      flatten(node[i], fmt::format("{}[{}]", prefix, i), out);
  } else if (node.IsScalar()) {
    out[prefix] = node.Scalar();
  } else {
    out[prefix] = "~";
  }
}

std::string num(double x) {
  return fmt::format("{}", x);
}

// An I/O fault (read-only, vanished or full folder): the command's I/O status (io_fault.hpp).
[[noreturn]] void fail_errno(const std::string& what, const fs::path& path) {
  throw IoFault(fmt::format("{}: {}: {}", path.string(), what, std::strerror(errno)));
}

}  // namespace

std::string ManifestSettings::differences(const ManifestSettings& o) const {
  std::vector<std::string> d;
  auto cmp = [&](const char* name, const std::string& a, const std::string& b) {
    if (a != b) d.push_back(fmt::format("{} {} -> {}", name, a, b));
  };
  cmp("duration_s", num(duration_s), num(o.duration_s));
  cmp("seed", std::to_string(master_seed), std::to_string(o.master_seed));
  cmp("seed derivation", seed_derivation, o.seed_derivation);
  cmp("format", format, o.format);
  cmp("trial folder", trial_folder, o.trial_folder);
  if (scene_yaml != o.scene_yaml) {
    std::map<std::string, std::string> a, b;
    try {
      flatten(YAML::Load(scene_yaml), "", a);
      flatten(YAML::Load(o.scene_yaml), "", b);
    } catch (const YAML::Exception&) {
      a.clear();
      b.clear();
    }
    std::vector<std::string> keys;
    for (const auto& [k, v] : a) {
      const auto it = b.find(k);
      if (it == b.end()) {
        keys.push_back(fmt::format("{} {} -> (none)", k, v));
      } else if (it->second != v) {
        keys.push_back(fmt::format("{} {} -> {}", k, v, it->second));
      }
    }
    for (const auto& [k, v] : b)
      if (a.find(k) == a.end()) keys.push_back(fmt::format("{} (none) -> {}", k, v));
    if (keys.empty()) keys.push_back("scene text");
    std::string list;
    for (std::size_t i = 0; i < keys.size() && i < 5; ++i) list += (i ? ", " : "") + keys[i];
    if (keys.size() > 5) list += fmt::format(" and {} more", keys.size() - 5);
    d.push_back("scene: " + list);
  }
  std::string out;
  for (const std::string& s : d) out += (out.empty() ? "" : "; ") + s;
  return out;
}

std::optional<Manifest> Manifest::load(const fs::path& folder) {
  const fs::path file = folder / kFileName;
  std::error_code ec;
  if (!fs::exists(file, ec)) return std::nullopt;
  Manifest m;
  try {
    const YAML::Node root = YAML::LoadFile(file.string());
    if (!root.IsMap() || root["format"].as<std::string>("") != kFormat)
      throw std::runtime_error(fmt::format("not a '{}' file", kFormat));
    m.package_version = root["package_version"].as<std::string>("");
    m.command_line = root["command_line"].as<std::string>("");
    const YAML::Node s = root["settings"];
    m.settings.scene_yaml = s["scene_yaml"].as<std::string>();
    m.settings.duration_s = s["duration_s"].as<double>();
    m.settings.master_seed = s["master_seed"].as<std::uint64_t>();
    m.settings.seed_derivation = s["seed_derivation"].as<std::string>();
    m.settings.format = s["format"].as<std::string>();
    m.settings.trial_folder = s["trial_folder"].as<std::string>();
    if (const YAML::Node t = root["trials"]; t && t.IsMap()) {
      for (const auto& kv : t) {
        ManifestTrial tr;
        tr.sha256 = kv.second["sha256"].as<std::string>();
        tr.seed = kv.second["seed"].as<std::uint64_t>();
        tr.bytes = kv.second["bytes"].as<std::uintmax_t>();
        m.trials[kv.first.as<std::string>()] = tr;
      }
    }
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(fmt::format("{}: unreadable manifest: {}", file.string(), e.what()));
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(fmt::format("{}: unreadable manifest: {}", file.string(), e.what()));
  }
  return m;
}

void Manifest::save(const fs::path& folder) const {
  YAML::Emitter y;
  y << YAML::BeginMap;
  y << YAML::Key << "format" << YAML::Value << kFormat;
  y << YAML::Key << "package_version" << YAML::Value << package_version;
  y << YAML::Key << "command_line" << YAML::Value << command_line;
  y << YAML::Key << "settings" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "duration_s" << YAML::Value << num(settings.duration_s);
  y << YAML::Key << "master_seed" << YAML::Value << settings.master_seed;
  y << YAML::Key << "seed_derivation" << YAML::Value << settings.seed_derivation;
  y << YAML::Key << "format" << YAML::Value << settings.format;
  y << YAML::Key << "trial_folder" << YAML::Value << settings.trial_folder;
  y << YAML::Key << "scene_yaml" << YAML::Value << YAML::Literal << settings.scene_yaml;
  y << YAML::EndMap;
  y << YAML::Key << "trials" << YAML::Value << YAML::BeginMap;
  for (const auto& [file, t] : trials) {
    y << YAML::Key << file << YAML::Value << YAML::Flow << YAML::BeginMap;
    y << YAML::Key << "sha256" << YAML::Value << t.sha256;
    y << YAML::Key << "seed" << YAML::Value << t.seed;
    y << YAML::Key << "bytes" << YAML::Value << t.bytes;
    y << YAML::EndMap;
  }
  y << YAML::EndMap;
  y << YAML::EndMap;
  const std::string text = std::string(y.c_str()) + "\n";

  const fs::path final_path = folder / kFileName;
  const fs::path tmp = folder / (std::string(".") + kFileName + ".tmp");
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail_errno("cannot create", tmp);
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      errno = err;
      fail_errno("cannot write", tmp);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    errno = err;
    fail_errno("cannot flush", tmp);
  }
  if (::rename(tmp.c_str(), final_path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    errno = err;
    fail_errno("cannot rename into place", final_path);
  }
  // The rename itself is durable only once the folder is flushed.
  const int dfd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

bool Manifest::verified(const fs::path& folder, const std::string& file) const {
  const auto it = trials.find(file);
  if (it == trials.end()) return false;
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(folder / file, ec);
  if (ec || size != it->second.bytes) return false;
  try {
    return sha256_file(folder / file) == it->second.sha256;
  } catch (const std::runtime_error&) {
    return false;
  }
}

FolderLock::FolderLock(const fs::path& folder, bool wait) {
  const fs::path file = folder / ".lock";
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) fail_errno("cannot open the folder's lock file", file);
  if (::flock(fd_, LOCK_EX | LOCK_NB) == 0) return;
  if (errno != EWOULDBLOCK) {
    const int err = errno;
    ::close(fd_);
    errno = err;
    fail_errno("cannot lock", file);
  }
  if (!wait) {
    ::close(fd_);
    throw std::runtime_error(fmt::format(
        "{}: another run is working on this folder (lock {}); wait for it, or leave out --no-wait "
        "to queue behind it",
        folder.string(), file.string()));
  }
  fmt::print(stderr, "experiment: {}: another run is working on this folder; waiting for it\n",
             folder.string());
  while (::flock(fd_, LOCK_EX) != 0) {
    if (errno == EINTR) continue;
    const int err = errno;
    ::close(fd_);
    errno = err;
    fail_errno("cannot lock", file);
  }
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the descriptor releases the flock
}

}  // namespace vibrobed::experiment
