#pragma once
/// \file vibration_record.hpp
/// A vibration record of a load: uniformly sampled signals (tip deflection, strain,
/// acceleration at several points, in any units) against time, as measured in the
/// paper's Sec. V ("vibration excitation and FFT analysis"). Sampling: N samples at
/// t_n = start_time + n dt, dt > 0. Units: time in s; signals in their own units
/// (each channel is normalised by its RMS before channels are combined, see
/// spectrum.hpp). Records are read from and written to CSV files by magmas::io
/// (magmas/io/record_file.hpp), or synthesised (free_decay.hpp, tap_test.hpp).
#include <Eigen/Core>
#include <string>
#include <vector>

namespace magmas::identification {

struct VibrationRecord {
  std::string source;                      ///< file name (or a label), used in messages
  std::vector<std::string> channel_names;  ///< signal column names, size C
  double start_time = 0.0;                 ///< time of the first sample, s
  double sample_interval = 0.0;            ///< dt, s (> 0)
  /// Samples, N x C (row n at time start_time + n dt).
  Eigen::MatrixXd signals;

  int samples() const { return static_cast<int>(signals.rows()); }
  int channels() const { return static_cast<int>(signals.cols()); }
  double duration() const { return sample_interval * samples(); }  ///< N dt, s
};

}  // namespace magmas::identification
