#pragma once

// "-" as a path: a stage reads its input from stdin and writes its output to
// stdout, so that stages chain in shell pipelines (README, "Shell pipelines").
//
// Stdin is read whole into memory (HDF5 opens the image with its core
// driver), so "-" suits the compact stage files, centroids onward; a frames
// file of many GB should be given by path. A failing stage writes nothing to
// stdout, and the next one then fails on "empty input from stdin".

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace mc {

inline bool IsStdStreamPath(const std::string& path) { return path == "-"; }

// The most bytes StdinBytes() accepts: $MC_STDIN_LIMIT_MB MiB, else 4096 MiB.
size_t StdinLimitBytes();

// All of stdin, read on the first call; later calls return the same bytes (a
// tool may open its input more than once). Throws UsageError when stdin is a
// terminal, InputError("stdin", ...) when it is empty, fails, or exceeds
// StdinLimitBytes(). Not thread-safe on the first call.
std::span<const uint8_t> StdinBytes();

// Throws UsageError when stdout is a terminal: binary data never go there.
void RequireStdoutIsNotTerminal();

// Writes all bytes to stdout (file descriptor 1). Throws InputError("stdout",
// ...) when that fails, e.g. when the reading end of the pipe has closed.
void WriteToStdout(std::span<const uint8_t> bytes);

// Copies the file at `path` to stdout in blocks (see WriteToStdout).
void CopyFileToStdout(const std::string& path);

}  // namespace mc
