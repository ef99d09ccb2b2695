#pragma once
/// \file Observables.hpp
/// Renamed rheology/Microstructure.hpp (simulation/Observables.hpp is the time-series row).
/// Kept only until simulation/Suspension.cpp includes the new name; then delete this file.
#include "rheology/Microstructure.hpp"
