//! One-sided amplitude spectra of sampled signals (rustfft).

use rustfft::{num_complex::Complex, FftPlanner};

use crate::config::SpectrumWindow;

/// A one-sided amplitude spectrum: `amplitude[k]` is the amplitude [signal unit] of the
/// harmonic at `k·df` [Hz]; `amplitude[0]` is the mean.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AmplitudeSpectrum {
    /// Frequency resolution [Hz].
    pub df: f64,
    /// Amplitudes, bins 0 ..= N/2.
    pub amplitude: Vec<f64>,
}

impl AmplitudeSpectrum {
    /// Spectrum of `x` sampled every `dt` [s], after the given window.
    pub fn of(x: &[f64], dt: f64, window: SpectrumWindow) -> Self {
        let n = x.len();
        if n < 2 {
            return Self::default();
        }
        let (taper, gain): (Box<dyn Fn(usize) -> f64>, f64) = match window {
            SpectrumWindow::Rectangular => (Box::new(|_| 1.0), 1.0),
            SpectrumWindow::Hann => (
                Box::new(move |i| {
                    0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos()
                }),
                0.5,
            ),
        };
        let mut buf: Vec<Complex<f64>> = x
            .iter()
            .enumerate()
            .map(|(i, &v)| Complex::new(v * taper(i), 0.0))
            .collect();
        FftPlanner::new().plan_fft_forward(n).process(&mut buf);
        let scale = 1.0 / (n as f64 * gain);
        let amplitude = (0..=n / 2)
            .map(|k| {
                let a = buf[k].norm() * scale;
                if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
                    a
                } else {
                    2.0 * a
                }
            })
            .collect();
        Self {
            df: 1.0 / (n as f64 * dt),
            amplitude,
        }
    }

    /// Frequency of bin `k` [Hz].
    pub fn frequency(&self, k: usize) -> f64 {
        k as f64 * self.df
    }

    /// Bin and amplitude of the largest non-DC component, or `None` if empty.
    pub fn dominant(&self) -> Option<(usize, f64)> {
        self.amplitude
            .iter()
            .enumerate()
            .skip(1)
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(k, &a)| (k, a))
    }

    /// Largest amplitude within `±half_width` bins of frequency `f` [Hz], with its bin.
    pub fn peak_near(&self, f: f64, half_width: usize) -> Option<(usize, f64)> {
        if self.amplitude.len() < 2 || self.df <= 0.0 {
            return None;
        }
        let c = (f / self.df).round() as usize;
        if c >= self.amplitude.len() {
            return None;
        }
        let lo = c.saturating_sub(half_width).max(1);
        let hi = (c + half_width).min(self.amplitude.len() - 1);
        (lo..=hi)
            .map(|k| (k, self.amplitude[k]))
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_amplitudes_of_a_periodic_signal() {
        // 3 periods of 30 Hz and 12 of 120 Hz over 0.1 s, mean 100.
        let dt = 1e-4;
        let x: Vec<f64> = (0..1000)
            .map(|i| {
                let t = i as f64 * dt;
                100.0
                    + 5.0 * (2.0 * std::f64::consts::PI * 30.0 * t).sin()
                    + 0.5 * (2.0 * std::f64::consts::PI * 120.0 * t).cos()
            })
            .collect();
        let s = AmplitudeSpectrum::of(&x, dt, SpectrumWindow::Rectangular);
        assert!((s.df - 10.0).abs() < 1e-9);
        assert!((s.amplitude[0] - 100.0).abs() < 1e-9);
        assert!((s.amplitude[3] - 5.0).abs() < 1e-9);
        assert!((s.amplitude[12] - 0.5).abs() < 1e-9);
        assert_eq!(s.dominant().unwrap().0, 3);
        let h = AmplitudeSpectrum::of(&x, dt, SpectrumWindow::Hann);
        assert!((h.amplitude[3] - 5.0).abs() < 1e-6);
    }
}
