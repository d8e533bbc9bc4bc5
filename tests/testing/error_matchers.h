// EXPECT_ERROR_NAMING(statement, needle): `statement` must throw core::Error whose message
// contains `needle` (a file, key or value the user needs to see).
#pragma once

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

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
