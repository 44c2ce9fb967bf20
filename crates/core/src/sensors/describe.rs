//! `vskye-viz check`'s description of the sensor set: every sensor's
//! rate and noise figures, as the mission sets them.

use super::SensorsConfig;

impl SensorsConfig {
    /// The sensor set for `vskye-viz check`.
    pub fn describe(&self) -> String {
        if !self.enabled {
            return "  sensors: off (controllers read the true state)\n".to_string();
        }
        let g = &self.gyro;
        let a = &self.accel;
        let imu_sigma = |d: f64| d * (self.imu_rate_hz / 2.0).sqrt();
        format!(
            "  sensors: on\n\
             \x20   imu {} Hz, delivered as the mean of {} sample(s)\n\
             \x20   gyro: noise {:.2e} rad/s/√Hz (σ {:.2e} rad/s per sample), bias σ {:.2e} rad/s, random walk {:.2e} rad/s/√s, scale σ {}\n\
             \x20   accel: noise {:.2e} m/s²/√Hz (σ {:.2e} m/s² per sample), bias σ {:.2e} m/s², random walk {:.2e} m/s²/√s, scale σ {}\n\
             \x20   mag {} Hz: field NED {:?} µT, noise σ {} µT, hard iron {:?} µT\n\
             \x20   baro {} Hz: noise σ {} Pa, drift σ {} Pa (τ {} s), offset {} Pa\n\
             \x20   gnss {} Hz, latency {} s ({}): position σ {} m white + {} m / {} m (h/v) Gauss-Markov τ {} s; velocity σ {} / {} m/s (h/v)\n\
             \x20   pitot {} Hz along X_B: noise σ {} Pa, offset {} Pa\n\
             {}",
            self.imu_rate_hz,
            self.imu_average,
            g.noise_density,
            imu_sigma(g.noise_density),
            g.bias_sigma,
            g.bias_random_walk,
            g.scale_sigma,
            a.noise_density,
            imu_sigma(a.noise_density),
            a.bias_sigma,
            a.bias_random_walk,
            a.scale_sigma,
            self.mag.rate_hz,
            self.mag.field_ned_ut,
            self.mag.noise_ut,
            self.mag.hard_iron_ut,
            self.baro.rate_hz,
            self.baro.noise_pa,
            self.baro.drift_sigma_pa,
            self.baro.drift_tau_s,
            self.baro.offset_pa,
            self.gnss.rate_hz,
            self.gnss.latency_s,
            match self.gnss.kind {
                super::gnss::GnssKind::Standard => "standard receiver",
                super::gnss::GnssKind::Rtk => "RTK fixed solution",
            },
            self.gnss.pos_noise_m,
            self.gnss.pos_markov_h_m,
            self.gnss.pos_markov_v_m,
            self.gnss.pos_markov_tau_s,
            self.gnss.vel_noise_h_m_s,
            self.gnss.vel_noise_v_m_s,
            self.pitot.rate_hz,
            self.pitot.noise_pa,
            self.pitot.offset_pa,
            self.describe_rangefinder(),
        )
    }

    /// The rangefinder's line of `describe`.
    fn describe_rangefinder(&self) -> String {
        let r = &self.rangefinder;
        if !r.enabled {
            return "    rangefinder: off (the landing reads the navigation altitude)\n"
                .to_string();
        }
        format!(
            "    rangefinder {} Hz along +X_B (down in hover): {}-{} m, noise σ {} m, \
             no return beyond {}° incidence, {} m to the ground on the pad\n",
            r.rate_hz,
            r.min_range_m,
            r.max_range_m,
            r.noise_m,
            r.max_incidence_deg,
            r.ground_clearance_m,
        )
    }
}
