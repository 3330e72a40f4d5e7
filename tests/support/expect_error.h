#pragma once

// Helpers for the bad-input tests: expect an InputError (optionally with the
// file, the line and key words of the problem) or an OptionsError, find the line of a marked spot
// in a test text, edit a test text, and damage a text at random.

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "core/util/error.h"
#include "core/util/options_check.h"

// EXPECT_THAT(text, HasSubstr(part)) without gmock.
#define EXPECT_CONTAINS(text, part)                          \
  EXPECT_NE(std::string(text).find(part), std::string::npos) \
      << "'" << (text) << "' does not contain '" << (part) << "'"

namespace mc::test {

// Runs `body`, expects an InputError, returns it.
template <typename Body>
InputError ExpectInputError(Body body) {
  try {
    body();
  } catch (const InputError& error) {
    return error;
  }
  ADD_FAILURE() << "no InputError was thrown";
  return InputError("", "", "");
}

// Runs `body`, expects an OptionsError (an Options struct's Validate()),
// returns its message ("" when none was thrown).
template <typename Body>
std::string ExpectOptionsError(Body body) {
  try {
    body();
  } catch (const OptionsError& error) {
    return error.what();
  }
  ADD_FAILURE() << "no OptionsError was thrown";
  return "";
}

// 1 to max_edits random edits of `text` (erase a run, insert, overwrite,
// truncate) with characters from `alphabet`; never returns an empty text.
inline std::string DamageText(const std::string& text, const std::string& alphabet, int max_edits,
                              std::mt19937& rng) {
  std::string damaged = text;
  const int edits = 1 + static_cast<int>(rng() % max_edits);
  for (int e = 0; e < edits; ++e) {
    const size_t pos = rng() % damaged.size();
    switch (rng() % 4) {
      case 0:
        damaged.erase(pos, 1 + rng() % 8);
        break;
      case 1:
        damaged.insert(pos, 1, alphabet[rng() % alphabet.size()]);
        break;
      case 2:
        damaged[pos] = alphabet[rng() % alphabet.size()];
        break;
      default:
        damaged.resize(pos);
        break;
    }
    if (damaged.empty()) damaged = "x";
  }
  return damaged;
}

// The 1-based line of the only line of `text` that contains `needle`.
inline int LineOf(const std::string& text, const std::string& needle) {
  int found = -1;
  int line = 1;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    if (text.substr(start, end - start).find(needle) != std::string::npos) {
      EXPECT_EQ(found, -1) << "'" << needle << "' is on more than one line";
      found = line;
    }
    start = end + 1;
    ++line;
  }
  EXPECT_NE(found, -1) << "'" << needle << "' is not in the text";
  return found;
}

// `text` with its first `from` replaced by `to`; a `from` the text lacks fails
// the test (the edit would test nothing).
inline std::string ReplaceFirst(std::string text, const std::string& from, const std::string& to) {
  const size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "'" << from << "' is not in the text";
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

// Runs `body` and checks that it throws an InputError that names `file`, whose
// place is "line <line>" (optionally ", column M"), and whose message contains
// every one of `words`. Any other outcome fails the test.
template <typename F>
void ExpectInputError(F&& body, const std::string& file, int line,
                      const std::vector<std::string>& words) {
  try {
    body();
    ADD_FAILURE() << "no InputError was thrown (expected one at line " << line << ")";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_EQ(e.file(), file) << message;
    const std::string expected_place = "line " + std::to_string(line);
    EXPECT_TRUE(e.place() == expected_place || e.place().rfind(expected_place + ",", 0) == 0)
        << "place '" << e.place() << "', expected '" << expected_place << "': " << message;
    EXPECT_NE(message.find(file + ": " + expected_place), std::string::npos) << message;
    for (const std::string& word : words) {
      EXPECT_NE(message.find(word), std::string::npos)
          << "'" << word << "' missing in: " << message;
    }
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected InputError, got another exception: " << e.what();
  }
}

}  // namespace mc::test
