//! `railvib contact`: the plane model's static wheel-on-rail contact at three mesh sizes,
//! frictionless and with friction, against the 2D Hertz line contact, into a folder.

use crate::config::RunConfig;
use crate::track::plane::contact::{hertz_line, solve, ContactStudy, CONVERGENCE_SIZES};

/// Solves the static contact at the three sizes of [`CONVERGENCE_SIZES`], frictionless and
/// with `mu`, under the single wheel's dead load, and writes `contact_pressure.csv`,
/// `contact_pressure.png` (with the 2D Hertz curve) and `contact.json` into `dir`.
pub fn write_study(
    cfg: &RunConfig,
    mu: f64,
    dir: &std::path::Path,
) -> Result<ContactStudy, crate::error::RunError> {
    use crate::output::plot::{line_plot, PlotSpec, Series};
    use crate::output::OutputError;
    cfg.validate()?;
    let t0 = std::time::Instant::now();
    let load = cfg.vehicle.dead_force();
    let (a, _) = hertz_line(
        load,
        cfg.track.plane.wheel.rim_thickness,
        cfg.track.plane.wheel.radius,
        cfg.track.rail.youngs_modulus,
    );
    let window = (3.0 * a).max(0.01);
    let mut solves = Vec::new();
    for &h in &CONVERGENCE_SIZES {
        for m in [0.0, mu] {
            let mut c = cfg.clone();
            c.track.plane.contact_element_size = h;
            solves.push(solve(&c, load, m, window)?);
            if mu == 0.0 {
                break;
            }
        }
    }
    let folder = crate::output::run_folder::RunFolder::create(dir)?;
    folder.write("config.toml", cfg.to_toml().as_bytes())?;
    folder.write_with("contact_pressure.csv", |w| {
        writeln!(
            w,
            "element_size [m],friction_coefficient [-],x [m],pressure [Pa],shear [Pa],hertz_pressure [Pa]"
        )?;
        for s in &solves {
            for i in 0..s.x.len() {
                writeln!(
                    w,
                    "{:e},{},{:.9e},{:.9e},{:.9e},{:.9e}",
                    s.element_size,
                    s.friction_coefficient,
                    s.x[i],
                    s.pressure[i],
                    s.shear[i],
                    s.hertz_pressure(s.x[i])
                )?;
            }
        }
        Ok(())
    })?;
    // Frictionless at every size, and friction at the default size (the curves coincide for
    // elastically similar bodies, so more would only hide each other).
    let mut series: Vec<(String, Vec<(f64, f64)>)> = solves
        .iter()
        .filter(|s| {
            s.friction_coefficient == 0.0 || (s.element_size - CONVERGENCE_SIZES[1]).abs() < 1e-12
        })
        .map(|s| {
            (
                format!(
                    "{:.4} mm{}",
                    s.element_size * 1e3,
                    if s.friction_coefficient > 0.0 {
                        format!(", μ = {}", s.friction_coefficient)
                    } else {
                        ", frictionless".into()
                    }
                ),
                s.x.iter()
                    .zip(&s.pressure)
                    .map(|(&x, &p)| (x * 1e3, p * 1e-6))
                    .collect(),
            )
        })
        .collect();
    if let Some(s) = solves.first() {
        let n = 400;
        let hertz = (0..=n)
            .map(|k| {
                let x = -window + 2.0 * window * k as f64 / n as f64;
                (x * 1e3, s.hertz_pressure(x) * 1e-6)
            })
            .collect();
        series.push(("2D Hertz".into(), hertz));
    }
    let plotted: Vec<Series<'_>> = series
        .iter()
        .map(|(label, points)| Series {
            label,
            points: points.clone(),
        })
        .collect();
    let title = format!(
        "{} — static contact pressure on the rail under {:.0} kN",
        cfg.name,
        load * 1e-3
    );
    line_plot(
        &folder.path("contact_pressure.png"),
        &PlotSpec {
            title: &title,
            x_label: "x − x_wheel [mm]",
            y_label: "contact pressure [MPa]",
        },
        &plotted,
    )?;
    let study = ContactStudy {
        case: cfg.name.clone(),
        solves,
        wall_time: t0.elapsed().as_secs_f64(),
    };
    let json = serde_json::to_string_pretty(&study).map_err(|e| OutputError::Serialise {
        path: folder.path("contact.json"),
        message: e.to_string(),
    })?;
    folder.write("contact.json", json.as_bytes())?;
    folder.finish(true, "")?;
    Ok(study)
}
