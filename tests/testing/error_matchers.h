// EXPECT_ERROR_NAMING(statement, needle): `statement` must throw core::Error whose message
// contains `needle` (a file, key or value the user needs to see). ErrorMessage(call): the message
// of the core::Error `call` throws, "" when it throws none.
#pragma once

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

#include <functional>
#include <string>

#define EXPECT_ERROR_NAMING(statement, needle)                                              \
  do {                                                                                      \
    try {                                                                                   \
      statement;                                                                            \
      ADD_FAILURE() << "no error thrown, expected one naming " << (needle);                 \
    } catch (const ::symfm6d::core::Error& error) {                                         \
      EXPECT_NE(std::string(error.what()).find(needle), std::string::npos) << error.what(); \
    }                                                                                       \
  } while (false)

namespace symfm6d::testing {

inline std::string ErrorMessage(const std::function<void()>& call) {
  try {
    call();
  } catch (const core::Error& error) {
    return error.what();
  }
  return "";
}

}  // namespace symfm6d::testing
