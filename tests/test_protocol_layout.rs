//! The step-protocol payloads have one layout everywhere: the Rust definitions
//! (`src/coupling/messages.rs`), the C header (`msgs/railvib_protocol.h`), the Python ctypes
//! mirror (`tools/railvib_protocol.py`) and the field tables of `msgs/PROTOCOL.md`. Every field
//! of every struct is compared (offset and size), with struct sizes, alignments, iceoryx2 type
//! names, protocol constants and enum values.
//!
//! The C part needs `cc`. The Python part runs the interpreter in `RAILVIB_PYTHON`, which
//! `tools/test.sh` sets (via `tools/python_env.sh`); without it the test fails.

use std::collections::BTreeMap;
use std::mem::{align_of, offset_of, size_of, MaybeUninit};
use std::path::{Path, PathBuf};
use std::process::Command;

use iceoryx2::prelude::ZeroCopySend;
use railvib::coupling::messages::{
    Control, ControlKind, InterfaceForce, InterfaceKind, Sender, TrackWelcome, VehicleHello,
    WaitCode, WheelState, MAX_WHEELS, PROTOCOL_VERSION, REASON_LEN, TEXT_LEN,
};

#[derive(Debug, Clone, PartialEq)]
struct Field {
    name: &'static str,
    offset: usize,
    size: usize,
}

#[derive(Debug, Clone)]
struct StructLayout {
    /// Rust (and Python) name.
    name: &'static str,
    /// C typedef in msgs/railvib_protocol.h.
    c_name: &'static str,
    /// C macro holding the iceoryx2 type name.
    c_type_name_macro: &'static str,
    size: usize,
    align: usize,
    type_name: &'static str,
    fields: Vec<Field>,
}

fn size_of_pointee<F>(_: *const F) -> usize {
    size_of::<F>()
}

/// The layout of a Rust payload: size, alignment, iceoryx2 type name and every listed field.
macro_rules! layout {
    ($t:ident, $c:literal, $m:literal, [$($f:ident),+ $(,)?]) => {{
        let probe = MaybeUninit::<$t>::uninit();
        let p = probe.as_ptr();
        StructLayout {
            name: stringify!($t),
            c_name: $c,
            c_type_name_macro: $m,
            size: size_of::<$t>(),
            align: align_of::<$t>(),
            // SAFETY: reads the type name of the derive; no layout assumption is made here.
            type_name: unsafe { <$t as ZeroCopySend>::type_name() },
            fields: vec![$(Field {
                name: stringify!($f),
                offset: offset_of!($t, $f),
                // SAFETY: `addr_of!` only computes the field's address, it reads nothing.
                size: size_of_pointee(unsafe { std::ptr::addr_of!((*p).$f) }),
            }),+],
        }
    }};
}

fn rust_layouts() -> Vec<StructLayout> {
    let all = vec![
        layout!(
            VehicleHello,
            "railvib_vehicle_hello",
            "RAILVIB_VEHICLE_HELLO_TYPE_NAME",
            [
                protocol_version,
                interface_kind,
                n_wheels,
                wait_strategy,
                wheel_state_size,
                interface_force_size,
                control_size,
                communication_step_ns,
                dt_limit,
                interface_mass,
                static_load,
                start_x,
                model_id,
            ]
        ),
        layout!(
            TrackWelcome,
            "railvib_track_welcome",
            "RAILVIB_TRACK_WELCOME_TYPE_NAME",
            [
                protocol_version,
                accepted,
                n_wheels,
                wait_strategy,
                interface_force_size,
                substeps,
                dt,
                n_steps,
                static_z,
                model_id,
                reason,
            ]
        ),
        layout!(
            WheelState,
            "railvib_wheel_state",
            "RAILVIB_WHEEL_STATE_TYPE_NAME",
            [
                step,
                time,
                n_wheels,
                reserved,
                x,
                z,
                vz,
                applied_force,
                applied_stiffness,
                applied_damping,
                speed,
                acceleration
            ]
        ),
        layout!(
            InterfaceForce,
            "railvib_interface_force",
            "RAILVIB_INTERFACE_FORCE_TYPE_NAME",
            [
                step, time, n_wheels, reserved, force, z_rail, vz_rail, in_contact, force_end,
                z_body, vz_body
            ]
        ),
        layout!(
            Control,
            "railvib_control",
            "RAILVIB_CONTROL_TYPE_NAME",
            [sender, kind, step, reason]
        ),
    ];
    // The listed fields must tile each struct: no padding, and no Rust field missing from the
    // lists above (a missing one would leave a gap).
    for s in &all {
        let mut fields = s.fields.clone();
        fields.sort_by_key(|f| f.offset);
        let mut end = 0;
        for f in &fields {
            assert_eq!(
                f.offset, end,
                "{}.{} starts at {} but the previous field ends at {end}: padding, or a field \
                 missing from the list in tests/test_protocol_layout.rs",
                s.name, f.name, f.offset
            );
            end = f.offset + f.size;
        }
        assert_eq!(
            end, s.size,
            "{}: fields end at {end}, struct is {} bytes",
            s.name, s.size
        );
        assert_eq!(s.align, 8, "{} alignment", s.name);
        assert_eq!(
            s.type_name,
            format!("railvib::{}", s.name),
            "{} type name",
            s.name
        );
    }
    all
}

/// Constants and enum values by their names in the C header (without `RAILVIB_`) and in
/// `railvib_protocol.constants()`.
fn rust_constants() -> BTreeMap<&'static str, u64> {
    BTreeMap::from([
        ("PROTOCOL_VERSION", u64::from(PROTOCOL_VERSION)),
        ("MAX_WHEELS", MAX_WHEELS as u64),
        ("TEXT_LEN", TEXT_LEN as u64),
        ("REASON_LEN", REASON_LEN as u64),
        ("INTERFACE_CONTACT", InterfaceKind::Contact as u64),
        ("INTERFACE_AXLE", InterfaceKind::Axle as u64),
        ("WAIT_BUSY", WaitCode::Busy as u64),
        ("WAIT_EVENT", WaitCode::Event as u64),
        ("WAIT_HYBRID", WaitCode::Hybrid as u64),
        ("SENDER_TRACK", Sender::Track as u64),
        ("SENDER_VEHICLE", Sender::Vehicle as u64),
        ("CONTROL_FINISH", ControlKind::Finish as u64),
        ("CONTROL_ABORT", ControlKind::Abort as u64),
        ("CONTROL_INTERRUPTED", ControlKind::Interrupted as u64),
    ])
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "railvib-test-{tag}-{}-{}",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(cmd: &mut Command, what: &str) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {what} ({cmd:?}): {e}"));
    assert!(
        out.status.success(),
        "{what} failed ({}):\n{}{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8 output")
}

/// A C program that prints, one per line, `struct NAME SIZE ALIGN TYPE_NAME`,
/// `field NAME FIELD OFFSET SIZE` and `const NAME VALUE`.
fn c_program(layouts: &[StructLayout], constants: &BTreeMap<&str, u64>) -> String {
    let mut c = String::from(
        "#include <stdio.h>\n#include \"railvib_protocol.h\"\n\n\
         #define FIELD(S, T, f) printf(\"field %s %s %zu %zu\\n\", S, #f, offsetof(T, f), sizeof(((T *)0)->f))\n\n\
         int main(void) {\n",
    );
    for s in layouts {
        c.push_str(&format!(
            "    printf(\"struct %s %zu %zu %s\\n\", \"{}\", sizeof({t}), (size_t)RAILVIB_ALIGNOF({t}), {m});\n",
            s.name,
            t = s.c_name,
            m = s.c_type_name_macro
        ));
        for f in &s.fields {
            c.push_str(&format!(
                "    FIELD(\"{}\", {}, {});\n",
                s.name, s.c_name, f.name
            ));
        }
    }
    for name in constants.keys() {
        c.push_str(&format!(
            "    printf(\"const %s %llu\\n\", \"{name}\", (unsigned long long)RAILVIB_{name});\n"
        ));
    }
    c.push_str("    return 0;\n}\n");
    c
}

#[test]
fn c_header_matches_the_rust_layouts() {
    let layouts = rust_layouts();
    let constants = rust_constants();
    let dir = temp_dir("c-layout");
    let src = dir.join("layout.c");
    std::fs::write(&src, c_program(&layouts, &constants)).unwrap();
    let exe = dir.join("layout");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    run(
        Command::new(&cc)
            .args(["-std=c11", "-Wall", "-Wextra", "-pedantic", "-Werror", "-I"])
            .arg(repo().join("msgs"))
            .arg(&src)
            .arg("-o")
            .arg(&exe),
        "the C compiler on a program including msgs/railvib_protocol.h",
    );
    let out = run(&mut Command::new(&exe), "the C layout program");

    let mut structs = BTreeMap::new();
    let mut fields = BTreeMap::new();
    let mut consts = BTreeMap::new();
    for line in out.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        let num = |s: &str| -> u64 {
            s.parse()
                .unwrap_or_else(|_| panic!("bad number in {line:?}"))
        };
        match w.as_slice() {
            ["struct", name, size, align, tn] => {
                structs.insert(name.to_string(), (num(size), num(align), tn.to_string()));
            }
            ["field", s, f, off, size] => {
                fields.insert((s.to_string(), f.to_string()), (num(off), num(size)));
            }
            ["const", name, v] => {
                consts.insert(name.to_string(), num(v));
            }
            _ => panic!("unexpected line from the C program: {line:?}"),
        }
    }
    let mut checked = 0;
    for s in &layouts {
        let (size, align, tn) = &structs[s.name];
        assert_eq!(*size as usize, s.size, "sizeof({}) in C vs Rust", s.c_name);
        assert_eq!(
            *align as usize, s.align,
            "alignof({}) in C vs Rust",
            s.c_name
        );
        assert_eq!(
            tn, s.type_name,
            "{} in C vs the Rust #[type_name]",
            s.c_type_name_macro
        );
        for f in &s.fields {
            let (off, size) = fields[&(s.name.to_string(), f.name.to_string())];
            assert_eq!(
                off as usize, f.offset,
                "offsetof({}, {}) in C vs Rust",
                s.c_name, f.name
            );
            assert_eq!(
                size as usize, f.size,
                "sizeof {}.{} in C vs Rust",
                s.c_name, f.name
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 51, "every field of the five structs is checked");
    for (name, v) in &constants {
        assert_eq!(consts.get(*name), Some(v), "RAILVIB_{name} in C vs Rust");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn python() -> PathBuf {
    match std::env::var_os("RAILVIB_PYTHON") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => panic!(
            "RAILVIB_PYTHON is not set: run the tests with tools/test.sh, which makes the Python \
             venv (tools/python_env.sh) and points RAILVIB_PYTHON at it; or set \
             RAILVIB_PYTHON=$(tools/python_env.sh)"
        ),
    }
}

fn python_json(arg: &str) -> serde_json::Value {
    let py = python();
    let out = run(
        Command::new(&py)
            .arg(repo().join("tools/railvib_protocol.py"))
            .arg(arg)
            .current_dir(repo()),
        &format!("{} tools/railvib_protocol.py {arg}", py.display()),
    );
    serde_json::from_str(&out)
        .unwrap_or_else(|e| panic!("railvib_protocol.py {arg}: bad JSON ({e}):\n{out}"))
}

#[test]
fn python_mirror_matches_the_rust_layouts() {
    let layouts = rust_layouts();
    let py = python_json("--layout");
    let py = py.as_object().expect("layout is a JSON object");
    let names: Vec<&str> = layouts.iter().map(|s| s.name).collect();
    let py_names: Vec<&str> = py.keys().map(String::as_str).collect();
    assert_eq!(
        {
            let mut n = py_names.clone();
            n.sort();
            n
        },
        {
            let mut n = names.clone();
            n.sort();
            n
        },
        "structs of tools/railvib_protocol.py"
    );
    let mut checked = 0;
    for s in &layouts {
        let p = &py[s.name];
        assert_eq!(
            p["size"].as_u64(),
            Some(s.size as u64),
            "{} size in Python vs Rust",
            s.name
        );
        assert_eq!(
            p["align"].as_u64(),
            Some(s.align as u64),
            "{} alignment in Python vs Rust",
            s.name
        );
        assert_eq!(
            p["type_name"].as_str(),
            Some(s.type_name),
            "{}.type_name() in Python vs Rust",
            s.name
        );
        let offsets = p["fields"].as_object().expect("fields");
        let sizes = p["field_sizes"].as_object().expect("field_sizes");
        let mut py_fields: Vec<&str> = offsets.keys().map(String::as_str).collect();
        let mut rust_fields: Vec<&str> = s.fields.iter().map(|f| f.name).collect();
        py_fields.sort();
        rust_fields.sort();
        assert_eq!(
            py_fields, rust_fields,
            "fields of {} in Python vs Rust",
            s.name
        );
        for f in &s.fields {
            assert_eq!(
                offsets[f.name].as_u64(),
                Some(f.offset as u64),
                "offset of {}.{} in Python vs Rust",
                s.name,
                f.name
            );
            assert_eq!(
                sizes[f.name].as_u64(),
                Some(f.size as u64),
                "size of {}.{} in Python vs Rust",
                s.name,
                f.name
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 51, "every field of the five structs is checked");

    let consts = python_json("--constants");
    for (name, v) in rust_constants() {
        assert_eq!(consts[name].as_u64(), Some(v), "{name} in Python vs Rust");
    }
    assert_eq!(
        consts.as_object().map(|o| o.len()),
        Some(rust_constants().len()),
        "constants of tools/railvib_protocol.py: {consts}"
    );
}

/// Size in bytes of a type written in the PROTOCOL.md tables: `u32`, `f64[8]`, `u8[128]`, …
fn doc_type_size(t: &str) -> Option<usize> {
    let (base, n) = match t.split_once('[') {
        Some((b, rest)) => (b, rest.strip_suffix(']')?.parse::<usize>().ok()?),
        None => (t, 1),
    };
    let size = match base {
        "u8" => 1,
        "u32" => 4,
        "u64" | "f64" => 8,
        _ => return None,
    };
    Some(size * n)
}

#[test]
fn protocol_md_tables_match_the_rust_layouts() {
    let path: &Path = &repo().join("msgs/PROTOCOL.md");
    let text = std::fs::read_to_string(path).expect("msgs/PROTOCOL.md");
    assert!(
        text.contains(&format!("(version {PROTOCOL_VERSION})")),
        "PROTOCOL.md title names version {PROTOCOL_VERSION}"
    );
    for s in rust_layouts() {
        // The section `## <Name> …` holds a table `| field | type | offset | unit | meaning |`.
        let start = text
            .find(&format!("\n## {} ", s.name))
            .unwrap_or_else(|| panic!("PROTOCOL.md has no section `## {} …`", s.name));
        let body = &text[start + 1..];
        let body = &body[..body[3..].find("\n## ").map_or(body.len(), |i| i + 3)];
        assert!(
            body.contains(&format!("{} bytes", s.size)),
            "PROTOCOL.md section {} states its size, {} bytes",
            s.name,
            s.size
        );
        let mut rows = Vec::new();
        for line in body.lines().filter(|l| l.starts_with('|')) {
            let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
            if cells.len() < 4 || cells[0] == "field" || cells[0].starts_with("---") {
                continue;
            }
            let name = cells[0].trim_matches('`');
            let size = doc_type_size(cells[1]).unwrap_or_else(|| {
                panic!("PROTOCOL.md {}.{name}: unknown type {:?}", s.name, cells[1])
            });
            let offset: usize = cells[2].parse().unwrap_or_else(|_| {
                panic!("PROTOCOL.md {}.{name}: bad offset {:?}", s.name, cells[2])
            });
            rows.push((name.to_string(), offset, size));
        }
        let expected: Vec<(String, usize, usize)> = s
            .fields
            .iter()
            .map(|f| (f.name.to_string(), f.offset, f.size))
            .collect();
        assert_eq!(
            rows, expected,
            "PROTOCOL.md table of {} (name, offset, size) vs Rust",
            s.name
        );
    }
}
