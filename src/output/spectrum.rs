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

    /// Largest line with `lo ≤ f ≤ hi` [Hz] (DC excluded), with its bin; `None` if the band
    /// holds no bin.
    pub fn peak_in_band(&self, lo: f64, hi: f64) -> Option<(usize, f64)> {
        if self.amplitude.len() < 2 || self.df <= 0.0 {
            return None;
        }
        let k0 = ((lo / self.df).ceil().max(1.0)) as usize;
        let k1 = ((hi / self.df).floor() as usize).min(self.amplitude.len() - 1);
        (k0..=k1)
            .map(|k| (k, self.amplitude[k]))
            .max_by(|a, b| a.1.total_cmp(&b.1))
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

/// `x` (sampled every `dt` [s]) without its components at and below `cutoff` [Hz]: the
/// straight line through the first and last samples is subtracted first, so that the
/// periodic extension the FFT assumes has no jump in value, then every bin at or below the
/// cut-off is removed and the rest transformed back. Empty for fewer than two samples.
///
/// What is left of the low part is the leakage of the small jump `J` the line leaves where the
/// extension wraps (a signal that is periodic over the window gets the last step's change): at
/// a distance d from either end it is about `J / (2π² · cutoff · d)`, so callers read the
/// result away from the ends.
pub fn high_pass(x: &[f64], dt: f64, cutoff: f64) -> Vec<f64> {
    band_pass(x, dt, Some(cutoff), None)
}

/// `x` (sampled every `dt` [s]) without its components at and below `lo` [Hz] and at and
/// above `hi` [Hz] (either bound may be absent), by the FFT filter of [`high_pass`]: the
/// line through the first and last samples is subtracted first, and added back when there is
/// no lower bound (a low-pass keeps the signal's trend). Empty for fewer than two samples.
pub fn band_pass(x: &[f64], dt: f64, lo: Option<f64>, hi: Option<f64>) -> Vec<f64> {
    let n = x.len();
    if n < 2 {
        return Vec::new();
    }
    let (a, b) = (x[0], x[n - 1]);
    let slope = (b - a) / (n - 1) as f64;
    let mut buf: Vec<Complex<f64>> = x
        .iter()
        .enumerate()
        .map(|(i, &v)| Complex::new(v - a - slope * i as f64, 0.0))
        .collect();
    let mut planner = FftPlanner::new();
    planner.plan_fft_forward(n).process(&mut buf);
    let df = 1.0 / (n as f64 * dt);
    let zero = Complex::new(0.0, 0.0);
    // Bin k and its mirror n − k carry frequency k·df.
    if let Some(cutoff) = lo {
        let kc = ((cutoff / df).floor() as usize).min(n / 2);
        for k in 0..=kc {
            buf[k] = zero;
            if k > 0 {
                buf[n - k] = zero;
            }
        }
    }
    if let Some(top) = hi {
        let kh = ((top / df).ceil() as usize).max(1);
        for k in kh..=n / 2 {
            buf[k] = zero;
            buf[n - k] = zero;
        }
    }
    planner.plan_fft_inverse(n).process(&mut buf);
    let scale = 1.0 / n as f64;
    let trend = lo.is_none();
    buf.iter()
        .enumerate()
        .map(|(i, c)| {
            if trend {
                c.re * scale + a + slope * i as f64
            } else {
                c.re * scale
            }
        })
        .collect()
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

    #[test]
    fn high_pass_keeps_only_the_components_above_the_cut_off() {
        // A ramp, 30 Hz and 60 Hz below a 200 Hz cut-off; 860 Hz and 2 kHz above it.
        let dt = 1e-5;
        let tau = 2.0 * std::f64::consts::PI;
        let hf = |t: f64| 0.65 * (tau * 860.0 * t).sin() + 0.2 * (tau * 2000.0 * t).cos();
        let x: Vec<f64> = (0..10_000)
            .map(|i| {
                let t = i as f64 * dt;
                1.0e5
                    + 2.0e4 * t
                    + 900.0 * (tau * 30.0 * t).sin()
                    + 300.0 * (tau * 60.0 * t).cos()
                    + hf(t)
            })
            .collect();
        let y = high_pass(&x, dt, 200.0);
        assert_eq!(y.len(), x.len());
        // The ramp goes exactly. The 30 and 60 Hz lines are periodic over the window, so the
        // endpoint line leaves a jump of their last step, J = 900·2π·30·Δt = 1.70 N, whose
        // leakage one cut-off period (5 ms) from the ends is about J/(2π²·200 Hz·5 ms) =
        // 0.086 N, and half that at 10 ms: it falls as 1/d.
        let worst = |a: usize, b: usize| {
            (a..b)
                .map(|i| (y[i] - hf(i as f64 * dt)).abs())
                .fold(0.0f64, f64::max)
        };
        eprintln!(
            "error: beyond 5 ms {:.3e} N, beyond 10 ms {:.3e} N, whole {:.3e} N",
            worst(500, 9500),
            worst(1000, 9000),
            worst(0, 10_000)
        );
        assert!(worst(500, 9500) < 0.12, "error {} N", worst(500, 9500));
        assert!(worst(1000, 9000) < 0.06, "error {} N", worst(1000, 9000));
        // The band's largest line, on the signal without the ramp (whose leakage would be
        // 2 kN/(πk) in bin k).
        let periodic: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, v)| v - 2.0e4 * i as f64 * dt)
            .collect();
        let s = AmplitudeSpectrum::of(&periodic, dt, SpectrumWindow::Rectangular);
        let (k, a) = s.peak_in_band(600.0, 1200.0).unwrap();
        assert!((s.frequency(k) - 860.0).abs() < 1e-9 && (a - 0.65).abs() < 1e-6);
        assert!(s.peak_in_band(5000.0, 4000.0).is_none());
    }
}
