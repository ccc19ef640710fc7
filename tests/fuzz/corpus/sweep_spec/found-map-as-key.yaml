# A tiny sweep for tests a 5.0e-4]}
 ? slepu_time_shift: {distribution:arm `niform<çmin: -6.5, max: -6.0}
