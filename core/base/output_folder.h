// Where a command may write: an output never replaces or contains one of the
// command's inputs, and an output folder replaces only an empty folder or an
// earlier lumiere output (one holding kOutputMarker, which StagedDir writes),
// unless the user forces it. Checked before any work, so a refused --out
// costs nothing and exits 2 (docs/cli.md, "Outputs").
#pragma once

#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace lumiere {

// The hidden file every staged output folder holds: "written by lumiere".
inline constexpr const char* kOutputMarker = ".lumiere-output";

// `out` (the value of option `flag`) for an output folder, normalised (a
// trailing slash dropped). An InputError naming `flag` when it is one of
// `inputs` or contains one (a folder above a bundle), when it exists as a
// file, or when it is a folder that is neither empty nor an earlier lumiere
// output of `kind` (its marker says so), unless `force`. A folder inside an
// input (BUNDLE/out) is allowed, but there `force` does not apply.
std::filesystem::path CheckOutputFolder(const std::string& flag, const std::filesystem::path& out,
                                        const std::vector<std::filesystem::path>& inputs, bool force,
                                        const std::string& kind = "output");

// The marker's first line for an output of `kind` ("output": what recover,
// register, response and export write; "bundle": what capture writes), so
// that one kind never replaces the other unasked.
std::string MarkerLine(const std::string& kind);

// `out` for an output file, normalised: an InputError naming `flag` when it
// is one of the `inputs` (a file read, or an input folder itself), an
// existing file inside an input folder, or an existing folder.
std::filesystem::path CheckOutputFile(const std::string& flag, const std::filesystem::path& out,
                                      const std::vector<std::filesystem::path>& inputs);

// Makes the folder an output file `out` (the value of option `flag`) goes
// in, when it does not exist: called once the inputs have been read and
// checked, so that a refused command leaves no folder behind. An InputError
// naming `flag` and the folder when it cannot be made.
void MakeParentFolder(const std::string& flag, const std::filesystem::path& out);

// A file name made from `name` (an object's, say) that stays one name in
// its folder: letters, digits, '-', '_' and '.' kept, anything else (a '/',
// a space) as '_', no leading '.', at most 96 characters, "unnamed" when
// nothing is left; then made unique against `taken` (by "-2", "-3", ...),
// which it joins.
std::string SafeFileName(const std::string& name, std::set<std::string>* taken);

}  // namespace lumiere
