// reference_calibration.h (POSIX, SIL only): the strain sensors' true calibration for the built-in
// plant, C[pF] = m * L[mm] + b per tendon 0..8, copied from
// base_station/tensegrity_base/data/reference/strain_calibration_open_source_platform.json (a real calibration of the
// open-source build). tests/python/firmware/test_reference_tables.py checks these numbers against
// the JSON. The firmware's own calibration is configuration (CONFIG / console), never this table.
#pragma once

namespace tg {

// TG_REFCAL_BEGIN
constexpr float kRefCalM[9] = {0.04506667f, 0.02903334f, 0.04660000f, 0.04613334f, 0.04620000f,
                               0.04026668f, 0.03535000f, 0.03629999f, 0.03255000f};
constexpr float kRefCalB[9] = {14.45733210f, 15.54866638f, 13.81800003f, 14.97866542f, 14.85400098f,
                               15.54133135f, 13.35450058f, 13.99500256f, 13.14649935f};
// TG_REFCAL_END

}  // namespace tg
