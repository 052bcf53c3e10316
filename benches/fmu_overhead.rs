//! Wall-time overhead of the FMU: a compiled FMI 3 master (this program: it loads the FMU's
//! library with dlopen and couples it to railvib's own vehicle, `VehicleNode`, so it does the
//! work `railvib vehicle` does) against `railvib run` of the same case, in alternating pairs.
//! It also checks that the two runs give the same contact-force statistics bit for bit (the
//! same vehicle code on both sides of the same protocol).
//!
//! `cargo build --release --workspace && cargo bench --bench fmu_overhead [-- PAIRS [CONFIG]]`
//! (default 5 pairs of the default case: axle interface at the 100 µs communication step).
//! Under `cargo test --all-targets` (no `--bench` argument) it runs one pair of a short coarse
//! case as a check of the bit-identity, with the test build's binary and FMU library.

use std::ffi::{c_char, c_int, c_void, CString};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use railvib::config::RunConfig;
use railvib::coupling::messages::{InterfaceForce, TrackWelcome, MAX_WHEELS, PROTOCOL_VERSION};
use railvib::coupling::VehicleNode;

type Instantiate = unsafe extern "C" fn(
    *const c_char,
    *const c_char,
    *const c_char,
    bool,
    bool,
    bool,
    bool,
    *const u32,
    usize,
    *mut c_void,
    Option<unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char)>,
    *mut c_void,
) -> *mut c_void;
type EnterInit = unsafe extern "C" fn(*mut c_void, bool, f64, f64, bool, f64) -> c_int;
type Inst = unsafe extern "C" fn(*mut c_void) -> c_int;
type Free = unsafe extern "C" fn(*mut c_void);
type GetF64 = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut f64, usize) -> c_int;
type SetF64 = unsafe extern "C" fn(*mut c_void, *const u32, usize, *const f64, usize) -> c_int;
type GetI32 = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut i32, usize) -> c_int;
type GetBool = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut bool, usize) -> c_int;
type SetBool = unsafe extern "C" fn(*mut c_void, *const u32, usize, *const bool, usize) -> c_int;
type SetStr =
    unsafe extern "C" fn(*mut c_void, *const u32, usize, *const *const c_char, usize) -> c_int;
type DoStep = unsafe extern "C" fn(
    *mut c_void,
    f64,
    f64,
    bool,
    *mut bool,
    *mut bool,
    *mut bool,
    *mut f64,
) -> c_int;

unsafe extern "C" fn log(
    _env: *mut c_void,
    status: c_int,
    _cat: *const c_char,
    msg: *const c_char,
) {
    if status != 0 {
        eprintln!("fmu: {}", std::ffi::CStr::from_ptr(msg).to_string_lossy());
    }
}

struct Lib(*mut c_void);

impl Lib {
    unsafe fn sym<T: Copy>(&self, name: &str) -> T {
        let c = CString::new(name).unwrap();
        let p = libc::dlsym(self.0, c.as_ptr());
        assert!(!p.is_null(), "{name} is missing from the FMU library");
        std::mem::transmute_copy(&p)
    }
}

fn check(code: c_int, what: &str) {
    assert_eq!(code, 0, "{what} returned status {code}");
}

/// Unpacks `fmu` into `dir`.
fn unzip(fmu: &Path, dir: &Path) {
    let f = std::fs::File::open(fmu).unwrap();
    let mut z = zip::ZipArchive::new(f).unwrap();
    z.extract(dir).unwrap();
}

/// One FMU run with railvib's vehicle into `folder`; the wall time of dlopen … free [s].
fn fmu_run(unzipped: &Path, cfg: &RunConfig, folder: &Path) -> f64 {
    use railvib::fmi::variables::{input_vr, output_vr, WheelInput as I, WheelOutput as O};
    let so = unzipped.join("binaries/x86_64-linux/railvib_track.so");
    let so_c = CString::new(so.to_str().unwrap()).unwrap();
    let t0 = Instant::now();
    unsafe {
        let handle = libc::dlopen(so_c.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL);
        assert!(!handle.is_null(), "cannot dlopen {}", so.display());
        let lib = Lib(handle);
        let instantiate: Instantiate = lib.sym("fmi3InstantiateCoSimulation");
        let enter: EnterInit = lib.sym("fmi3EnterInitializationMode");
        let exit: Inst = lib.sym("fmi3ExitInitializationMode");
        let terminate: Inst = lib.sym("fmi3Terminate");
        let free: Free = lib.sym("fmi3FreeInstance");
        let get: GetF64 = lib.sym("fmi3GetFloat64");
        let set: SetF64 = lib.sym("fmi3SetFloat64");
        let get_i: GetI32 = lib.sym("fmi3GetInt32");
        let get_b: GetBool = lib.sym("fmi3GetBoolean");
        let set_b: SetBool = lib.sym("fmi3SetBoolean");
        let set_s: SetStr = lib.sym("fmi3SetString");
        let do_step: DoStep = lib.sym("fmi3DoStep");
        let text = std::fs::read_to_string(unzipped.join("resources/config.toml")).unwrap();
        let token = CString::new(railvib::fmi::token(&text, railvib::fmi::FmiVersion::V3)).unwrap();
        let res = CString::new(format!("{}/", unzipped.join("resources").display())).unwrap();
        let name = CString::new("bench").unwrap();
        let inst = instantiate(
            name.as_ptr(),
            token.as_ptr(),
            res.as_ptr(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            Some(log),
            std::ptr::null_mut(),
        );
        assert!(!inst.is_null(), "instantiate failed");
        check(set_b(inst, &5, 1, &false, 1), "set ros");
        let f = CString::new(folder.to_str().unwrap()).unwrap();
        check(set_s(inst, &4, 1, &f.as_ptr(), 1), "set run_folder");
        check(
            enter(inst, false, 0.0, 0.0, true, cfg.motion.end_time),
            "enterInitializationMode",
        );
        check(exit(inst), "exitInitializationMode");
        let mut node = VehicleNode::new(cfg);
        let nw = node.n_wheels();
        let mut dt = 0.0;
        check(get(inst, &10, 1, &mut dt, 1), "get track_dt");
        let mut ints = [0i32; 2];
        check(
            get_i(inst, [11u32, 12].as_ptr(), 2, ints.as_mut_ptr(), 2),
            "get substeps",
        );
        let mut w = TrackWelcome {
            protocol_version: PROTOCOL_VERSION,
            accepted: 1,
            n_wheels: nw as u32,
            wait_strategy: 0,
            interface_force_size: std::mem::size_of::<InterfaceForce>() as u32,
            substeps: ints[0] as u32,
            dt,
            n_steps: ints[1] as u64,
            static_z: [0.0; MAX_WHEELS],
            model_id: [0; 64],
            reason: [0; 128],
        };
        for i in 0..nw {
            let vr = output_vr(i, O::X) + 2;
            check(get(inst, &vr, 1, &mut w.static_z[i], 1), "get static_z");
        }
        node.start(&w).unwrap();
        let h = node.communication_step();
        let mut in_vr = Vec::new();
        for i in 0..nw {
            for k in [
                I::Z,
                I::Vz,
                I::AppliedForce,
                I::AppliedStiffness,
                I::AppliedDamping,
            ] {
                in_vr.push(input_vr(i, k));
            }
        }
        let mut out_vr = Vec::new();
        for i in 0..nw {
            for k in [
                O::Force,
                O::ForceEnd,
                O::RailZ,
                O::RailVz,
                O::BodyZ,
                O::BodyVz,
            ] {
                out_vr.push(output_vr(i, k));
            }
        }
        let contact_vr: Vec<u32> = (0..nw).map(|i| output_vr(i, O::InContact)).collect();
        let mut vals = vec![0.0; in_vr.len()];
        let mut outs = vec![0.0; out_vr.len()];
        let mut touch = vec![false; nw];
        let (mut a, mut b, mut c) = (false, false, false);
        let mut last = 0.0;
        for k in 0..w.n_steps {
            let ws = node.pop_outgoing().expect("a message is due");
            for i in 0..nw {
                vals[5 * i..5 * i + 5].copy_from_slice(&[
                    ws.z[i],
                    ws.vz[i],
                    ws.applied_force[i],
                    ws.applied_stiffness[i],
                    ws.applied_damping[i],
                ]);
            }
            check(
                set(inst, in_vr.as_ptr(), in_vr.len(), vals.as_ptr(), vals.len()),
                "set",
            );
            check(
                do_step(
                    inst,
                    k as f64 * h,
                    h,
                    true,
                    &mut a,
                    &mut b,
                    &mut c,
                    &mut last,
                ),
                "doStep",
            );
            check(
                get(
                    inst,
                    out_vr.as_ptr(),
                    out_vr.len(),
                    outs.as_mut_ptr(),
                    outs.len(),
                ),
                "get",
            );
            check(
                get_b(inst, contact_vr.as_ptr(), nw, touch.as_mut_ptr(), nw),
                "get in_contact",
            );
            let mut f = InterfaceForce {
                step: k,
                time: k as f64 * h,
                n_wheels: nw as u32,
                ..InterfaceForce::default()
            };
            for i in 0..nw {
                let o = &outs[6 * i..6 * i + 6];
                f.force[i] = o[0];
                f.force_end[i] = o[1];
                f.z_rail[i] = o[2];
                f.vz_rail[i] = o[3];
                f.z_body[i] = o[4];
                f.vz_body[i] = o[5];
                f.in_contact[i] = u32::from(touch[i]);
            }
            node.advance(&f).unwrap();
        }
        check(terminate(inst), "terminate");
        free(inst);
        libc::dlclose(handle);
    }
    t0.elapsed().as_secs_f64()
}

fn own_run(exe: &Path, config: &Path, sets: &[String], folder: &Path) -> f64 {
    let t0 = Instant::now();
    let st = Command::new(exe)
        .arg("run")
        .arg(config)
        .args(sets)
        .args(["--no-ros", "--quiet", "--out"])
        .arg(folder)
        .status()
        .unwrap();
    assert!(st.success());
    t0.elapsed().as_secs_f64()
}

/// The track's stepping-loop wall time of a run folder [s] (summary.json `wall_time`).
fn loop_wall(folder: &Path) -> f64 {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(folder.join("summary.json")).unwrap())
            .unwrap();
    s["wall_time"].as_f64().unwrap()
}

fn force_stats(folder: &Path) -> Vec<u64> {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(folder.join("summary.json")).unwrap())
            .unwrap();
    let mut v = Vec::new();
    for w in s["wheels"].as_array().unwrap() {
        for k in [
            "mean",
            "min",
            "max",
            "rms",
            "rms_dynamic",
            "dominant_amplitude",
        ] {
            v.push(w["contact_force"][k].as_f64().unwrap().to_bits());
        }
    }
    v
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let bench = std::env::args().any(|a| a == "--bench");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let (pairs, config, sets) = if bench {
        let pairs: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(5);
        let config = args
            .get(1)
            .map(PathBuf::from)
            .unwrap_or_else(|| root.join("launch_configs/beam_single_21.toml"));
        (pairs, config, Vec::new())
    } else {
        let short = [
            "track.mesh.element_size=0.00875",
            "motion.ramp_time=0.02",
            "motion.end_time=0.04",
            "integration.threads=1",
            "output.plots=false",
        ];
        let sets = short
            .iter()
            .flat_map(|s| ["--set".to_string(), s.to_string()])
            .collect();
        (1, root.join("launch_configs/beam_single_21.toml"), sets)
    };
    // The binary of this build (release under cargo bench, the test build under cargo test)
    // and the FMU library beside it.
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_railvib"));
    let so = exe.with_file_name(railvib::fmi::LIBRARY_FILE);
    assert!(
        so.is_file(),
        "{} is missing: build it with `cargo build --release --workspace` (cargo bench) or \
         `cargo build --profile test -p railvib-fmu` (cargo test; tools/test.sh does)",
        so.display()
    );
    let tmp = std::env::temp_dir().join(format!("railvib-fmu-bench-{}", std::process::id()));
    let t0 = Instant::now();
    let st = Command::new(&exe)
        .arg("fmu")
        .arg(&config)
        .args(&sets)
        .args(["--quiet", "--out"])
        .arg(&tmp)
        .status()
        .unwrap();
    assert!(st.success());
    let build = t0.elapsed().as_secs_f64();
    let fmu = tmp.join("railvib_track.fmu");
    let size = std::fs::metadata(&fmu).unwrap().len();
    let unzipped = tmp.join("unzipped");
    unzip(&fmu, &unzipped);
    let cfg =
        RunConfig::from_file_with_overrides(&unzipped.join("resources/config.toml"), &[]).unwrap();
    println!(
        "railvib fmu: {build:.2} s, {:.1} MB; case {} ({} interface, communication step {} s)",
        size as f64 / 1e6,
        cfg.name,
        railvib::coupling::messages::InterfaceKind::from(cfg.coupling.interface).name(),
        cfg.coupling.communication_step
    );
    let mut ratios = Vec::new();
    let mut loops = Vec::new();
    for p in 0..pairs {
        let (own_dir, fmu_dir) = (tmp.join(format!("own{p}")), tmp.join(format!("fmu{p}")));
        // Alternate the order, so that a drift of the host's speed favours neither.
        let (own, via) = if p % 2 == 0 {
            let o = own_run(&exe, &config, &sets, &own_dir);
            (o, fmu_run(&unzipped, &cfg, &fmu_dir))
        } else {
            let f = fmu_run(&unzipped, &cfg, &fmu_dir);
            (own_run(&exe, &config, &sets, &own_dir), f)
        };
        assert_eq!(
            force_stats(&own_dir),
            force_stats(&fmu_dir),
            "the FMU run's contact force differs from railvib's own run"
        );
        ratios.push(via / own);
        let (lo, lf) = (loop_wall(&own_dir), loop_wall(&fmu_dir));
        loops.push(lf / lo);
        println!(
            "pair {p}: railvib run {own:.3} s, FMU {via:.3} s, ratio {:.4}; the track's stepping loop {lo:.3} s / {lf:.3} s, ratio {:.4}",
            via / own,
            lf / lo
        );
    }
    loops.sort_by(|a, b| a.total_cmp(b));
    println!(
        "median ratio of the track's stepping loop, FMU / railvib run: {:.4} (min {:.4}, max {:.4})",
        loops[loops.len() / 2],
        loops[0],
        loops[loops.len() - 1]
    );
    ratios.sort_by(|a, b| a.total_cmp(b));
    println!(
        "median ratio FMU / railvib run: {:.4} (min {:.4}, max {:.4}); contact-force statistics bit-identical",
        ratios[ratios.len() / 2],
        ratios[0],
        ratios[ratios.len() - 1]
    );
    let _ = std::fs::remove_dir_all(&tmp);
}
