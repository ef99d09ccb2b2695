#pragma once
/// \file Version.hpp
/// The version of fibershear. It is kept in one place, `project(fibershear VERSION ...)` in
/// CMakeLists.txt, which defines FIBERSHEAR_VERSION for every target that links core.

namespace fibershear {

inline constexpr const char* version = FIBERSHEAR_VERSION;

} // namespace fibershear
