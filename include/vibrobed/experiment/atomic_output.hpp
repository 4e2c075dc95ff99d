// Replacing a folder of results so that a reader never sees half an old and half a new set:
// the new files are written into a temporary sibling folder, then swapped in with one
// renameat2(RENAME_EXCHANGE) (Linux >= 3.15; a plain rename when the target does not exist).
#pragma once

#include <filesystem>
#include <set>
#include <string>

namespace vibrobed::experiment {

/// A fresh, empty sibling of `target` ("<target>.tmp-<pid>"), created.
std::filesystem::path make_temp_sibling(const std::filesystem::path& target);

/// Moves the files of `staged` (made by make_temp_sibling) into `target`:
/// - target absent, or holding only files named in `own_names`: the folders are exchanged
///   atomically and the old one removed;
/// - target holding other entries too (a user's folder): those are kept; each staged file is
///   renamed over its old copy, `last` (e.g. "report.txt") last, so a complete report means a
///   complete set. Each rename is atomic.
/// `staged` is gone afterwards. Throws std::runtime_error with one line naming the folder.
void publish_folder(const std::filesystem::path& staged, const std::filesystem::path& target,
                    const std::set<std::string>& own_names, const std::string& last);

}  // namespace vibrobed::experiment
