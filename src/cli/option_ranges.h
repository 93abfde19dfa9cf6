#pragma once
// The range checks of command-line options: every integer and floating option of every command
// takes one of these validators, so a negative, overflowing, NaN or absurd value is a usage
// error (exit 2) naming the option, never a wrapped integer or a silent default.
//
// They check the option's text before CLI11 converts it: CLI11 reads "-5" into an unsigned as
// 2^64 − 5 and 18446744073709551616 as 2^64 − 1, and lets "nan" through its number checks.
#include "core/conventions.h"  // kPolarAngleDeg, kAzimuthDeg
#include "core/interval.h"

#include <CLI/CLI.hpp>

#include <cstdint>
#include <limits>

namespace gonio::cli {

// A whole decimal number (optional '-', digits only) in [lo, hi].
CLI::Validator integer_in(std::int64_t lo, std::int64_t hi);

// A finite number in `range`.
CLI::Validator number_in(const Interval& range);

// The limits the commands share.
inline constexpr std::int64_t kMaxThreads = 1024;  // 0 is "all cores"; more threads than this is a typo
// Rays per light position: the instrument's u32 rays register; about 48 min of tracing at 1.5 M rays/s.
inline constexpr std::int64_t kMaxRays = std::numeric_limits<std::uint32_t>::max();
inline constexpr std::int64_t kMaxSeed = std::numeric_limits<std::int64_t>::max();  // as a campaign file's seed
inline constexpr std::int64_t kMaxBounces = 1'000'000;
inline constexpr std::int64_t kMaxReplicates = 1024;  // at least 2: the error bar is their spread
inline constexpr std::int64_t kMaxFitStarts = 1000;

inline constexpr Interval kApertureDeg{0.0, 10.0, true, false};  // detector half-angle
inline constexpr Interval kDivergenceDeg{0.0, 45.0};             // beam half-angle
inline constexpr Interval kSpotDiameter{0.0, 1e6};               // sample units; 0 fills the sample
// gonio measure --in-plane: at most 1790 detectors across the plane (finer than 0.1° is below any
// aperture, and a tiny step would allocate without bound).
inline constexpr Interval kInPlaneStepDeg{0.1, 90.0};
inline constexpr Interval kRefractiveIndex{0.0, 1000.0, true, false};  // n of n + ik
inline constexpr Interval kExtinctionIndex{0.0, 1000.0};               // k of n + ik
inline constexpr Interval kWavelengthNm{0.0, 1e6, true, false};        // the material tables say where they end

}  // namespace gonio::cli
