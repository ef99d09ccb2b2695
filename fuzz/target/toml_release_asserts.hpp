#pragma once
/// \file toml_release_asserts.hpp
/// Included before everything in the fuzz build (see CMakeLists.txt): toml++'s internal
/// assertions compiled out as in the Release build, without NDEBUG (under which clang turns
/// them into __builtin_assume).
#define TOML_ASSERT(expr) static_assert(true)
