//! The cost of the FMI 2.0 C ABI in the closed loop (a benchmark, not a test): a closed-loop
//! exchange with every value read and written at every communication point, through the symbols
//! of the built shared library loaded with `libloading`, as an importer loads the binary inside an
//! FMU. (The Rust master, `master/src/cosim`, makes 7 calls per point, 5 get/set and the 2
//! DoSteps: it reads J once at the end and the impulse counters only around an impulse.)
//!
//! Per step: fmi2GetReal of the plant's 18 measured outputs (rho, rhodot, r_c, v_c, r_d, v_d),
//! fmi2SetReal of the controller's 18 inputs, fmi2GetReal of its 12 outputs (q_m,
//! next_impulse_time, J, dv, e_pos, e_vel), fmi2GetInteger of its impulse_count, fmi2SetReal of
//! the plant's q_m and dv, fmi2SetInteger of its impulse_count, fmi2GetReal of the plant's f_L,
//! then fmi2DoStep of both. Printed: microseconds per step of the whole loop, of the exchange
//! alone (the same calls without DoStep; each get after a set refreshes outputs), of the plant's
//! side alone (its calls and its DoStep, the command held), and of single calls with no refresh
//! pending (the ABI and the value dispatch only), as the median of `--repeat` runs.
//!
//! `cargo bench --bench fmi_get_set [-- --lib PATH --md DIR --h 0.1 --steps N --repeat R]`:
//! `--lib` another build of the library (default: this crate's, built here in release) with
//! `--md` the modelDescription directory of that build (default: the committed one), for
//! before/after comparisons of two builds.

use libloading::Library;
use std::ffi::{CString, c_char, c_int, c_void};
use std::path::{Path, PathBuf};
use std::time::Instant;

type Inst = *mut c_void;
type Status = c_int;

/// fmi2CallbackFunctions with every callback absent (the FMU then logs nothing).
#[repr(C)]
struct Callbacks {
    logger: Option<unsafe extern "C" fn()>,
    allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    component_environment: *mut c_void,
}

type FnInstantiate = unsafe extern "C" fn(
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const Callbacks,
    c_int,
    c_int,
) -> Inst;
type FnSetup = unsafe extern "C" fn(Inst, c_int, f64, f64, c_int, f64) -> Status;
type FnCall = unsafe extern "C" fn(Inst) -> Status;
type FnFree = unsafe extern "C" fn(Inst);
type FnGetReal = unsafe extern "C" fn(Inst, *const u32, usize, *mut f64) -> Status;
type FnSetReal = unsafe extern "C" fn(Inst, *const u32, usize, *const f64) -> Status;
type FnGetInt = unsafe extern "C" fn(Inst, *const u32, usize, *mut c_int) -> Status;
type FnSetInt = unsafe extern "C" fn(Inst, *const u32, usize, *const c_int) -> Status;
type FnDoStep = unsafe extern "C" fn(Inst, f64, f64, c_int) -> Status;

/// The fmi2 entry points the loop uses.
struct Api {
    instantiate: FnInstantiate,
    setup: FnSetup,
    enter_init: FnCall,
    exit_init: FnCall,
    free: FnFree,
    get_real: FnGetReal,
    set_real: FnSetReal,
    get_integer: FnGetInt,
    set_integer: FnSetInt,
    do_step: FnDoStep,
    _lib: Library,
}

fn sym<T: Copy>(lib: &Library, name: &str) -> T {
    // SAFETY: each T is the fmi2FunctionTypes.h signature of the symbol it is read for.
    unsafe { *lib.get::<T>(name.as_bytes()).unwrap_or_else(|e| panic!("symbol {name}: {e}")) }
}

impl Api {
    fn load(path: &Path) -> Api {
        // SAFETY: the library is a build of this crate; loading it runs no foreign initializers.
        let lib = unsafe { Library::new(path) }.unwrap_or_else(|e| panic!("load {}: {e}", path.display()));
        Api {
            instantiate: sym(&lib, "fmi2Instantiate"),
            setup: sym(&lib, "fmi2SetupExperiment"),
            enter_init: sym(&lib, "fmi2EnterInitializationMode"),
            exit_init: sym(&lib, "fmi2ExitInitializationMode"),
            free: sym(&lib, "fmi2FreeInstance"),
            get_real: sym(&lib, "fmi2GetReal"),
            set_real: sym(&lib, "fmi2SetReal"),
            get_integer: sym(&lib, "fmi2GetInteger"),
            set_integer: sym(&lib, "fmi2SetInteger"),
            do_step: sym(&lib, "fmi2DoStep"),
            _lib: lib,
        }
    }
}

/// The GUID and the value references by name of one FMI 2 modelDescription.xml.
struct Description {
    guid: CString,
    vrs: Vec<(String, u32)>,
}

fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let start = tag.find(&format!(" {name}=\""))? + name.len() + 3;
    Some(&tag[start..start + tag[start..].find('"')?])
}

impl Description {
    fn read(path: &Path) -> Description {
        let xml = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
        let guid = attr(&xml, "guid").unwrap_or_else(|| panic!("{}: no guid", path.display()));
        let vrs = xml
            .split("<ScalarVariable ")
            .skip(1)
            .map(|tag| {
                let tag = format!(" {tag}");
                let tag = tag.as_str();
                let name = attr(tag, "name").expect("name").to_string();
                let vr = attr(tag, "valueReference").and_then(|v| v.parse().ok()).expect("valueReference");
                (name, vr)
            })
            .collect();
        Description { guid: CString::new(guid).expect("guid"), vrs }
    }

    fn vr(&self, name: &str) -> u32 {
        self.vrs.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no variable {name}")).1
    }

    fn vrs(&self, names: &[String]) -> Vec<u32> {
        names.iter().map(|n| self.vr(n)).collect()
    }
}

/// `<base>_x`, `<base>_y`, `<base>_z` for each base.
fn names(bases: &[&str]) -> Vec<String> {
    bases.iter().flat_map(|b| ["x", "y", "z"].map(|a| format!("{b}_{a}"))).collect()
}

#[track_caller]
fn ok(s: Status) {
    assert_eq!(s, 0, "an fmi2 call returned status {s}");
}

/// One co-simulation instance, initialized at t = 0, freed on drop.
struct Fmu<'a> {
    api: &'a Api,
    c: Inst,
}

impl<'a> Fmu<'a> {
    fn new(api: &'a Api, name: &str, guid: &CString) -> Fmu<'a> {
        let cb = Box::leak(Box::new(Callbacks {
            logger: None,
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: std::ptr::null_mut(),
        }));
        let name = CString::new(name).expect("name");
        // SAFETY: valid strings and callbacks that outlive the instance (leaked).
        let c = unsafe { (api.instantiate)(name.as_ptr(), 1, guid.as_ptr(), c"".as_ptr(), cb, 0, 0) };
        assert!(!c.is_null(), "fmi2Instantiate returned NULL (GUID of another build?)");
        // SAFETY: c is a live instance here and in every call below.
        unsafe {
            ok((api.setup)(c, 0, 0.0, 0.0, 0, 0.0));
            ok((api.enter_init)(c));
        }
        Fmu { api, c }
    }

    fn exit_init(&self) {
        ok(unsafe { (self.api.exit_init)(self.c) });
    }

    fn get(&self, vrs: &[u32], out: &mut [f64]) {
        assert_eq!(vrs.len(), out.len());
        ok(unsafe { (self.api.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) });
    }

    fn set(&self, vrs: &[u32], v: &[f64]) {
        assert_eq!(vrs.len(), v.len());
        ok(unsafe { (self.api.set_real)(self.c, vrs.as_ptr(), vrs.len(), v.as_ptr()) });
    }

    fn get_int(&self, vr: u32) -> c_int {
        let mut v = 0;
        ok(unsafe { (self.api.get_integer)(self.c, &vr, 1, &mut v) });
        v
    }

    fn set_int(&self, vr: u32, v: c_int) {
        ok(unsafe { (self.api.set_integer)(self.c, &vr, 1, &v) });
    }

    fn step(&self, t: f64, h: f64) {
        ok(unsafe { (self.api.do_step)(self.c, t, h, 1) });
    }
}

impl Drop for Fmu<'_> {
    fn drop(&mut self) {
        // SAFETY: c came from fmi2Instantiate and is freed once.
        unsafe { (self.api.free)(self.c) };
    }
}

/// The wiring of the loop.
struct Loop<'a> {
    plant: Fmu<'a>,
    ctrl: Fmu<'a>,
    plant_out: Vec<u32>,
    ctrl_in: Vec<u32>,
    ctrl_out: Vec<u32>,
    ctrl_count: u32,
    plant_q: u32,
    plant_dv: Vec<u32>,
    plant_count: u32,
    f_l: Vec<u32>,
    meas: [f64; 18],
    out: [f64; 12],
    f: [f64; 3],
}

impl Loop<'_> {
    /// The master's exchange at one communication point.
    fn exchange(&mut self) {
        self.plant.get(&self.plant_out, &mut self.meas);
        self.ctrl.set(&self.ctrl_in, &self.meas);
        self.ctrl.get(&self.ctrl_out, &mut self.out);
        let count = self.ctrl.get_int(self.ctrl_count);
        self.plant.set(&[self.plant_q], &self.out[..1]);
        self.plant.set(&self.plant_dv, &self.out[3..6]);
        self.plant.set_int(self.plant_count, count);
        self.plant.get(&self.f_l, &mut self.f);
    }
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    x[x.len() / 2]
}

/// The crate's cdylib, built in release (as the C-ABI tests build it).
fn built_library() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let status = std::process::Command::new(env!("CARGO"))
        .args(["build", "--release", "--lib", "-p", "lorentz_formation"])
        .current_dir(root)
        .status()
        .expect("run cargo build");
    assert!(status.success(), "cargo build of the cdylib failed");
    let name = format!("{}lorentz_formation{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    root.join("target").join("release").join(name)
}

fn main() {
    let (mut lib, mut md, mut h, mut steps, mut repeat) = (None, None, 0.1, 100_000usize, 5usize);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--lib" => lib = Some(PathBuf::from(value())),
            "--md" => md = Some(PathBuf::from(value())),
            "--h" => h = value().parse().expect("--h SECONDS"),
            "--steps" => steps = value().parse().expect("--steps N"),
            "--repeat" => repeat = value().parse().expect("--repeat N"),
            "--bench" => {}
            other => panic!("unknown argument {other}"),
        }
    }
    let lib = lib.unwrap_or_else(built_library);
    let md = md.unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("modelDescription"));
    let api = Api::load(&lib);
    let pd = Description::read(&md.join("FormationPlant/fmi2/modelDescription.xml"));
    let cd = Description::read(&md.join("HybridLqrController/fmi2/modelDescription.xml"));
    let meas = names(&["rho", "rhodot", "r_c", "v_c", "r_d", "v_d"]);
    let mut ctrl_out = vec!["q_m".to_string(), "next_impulse_time".to_string(), "J".to_string()];
    ctrl_out.extend(names(&["dv", "e_pos", "e_vel"]));

    let (mut full, mut exchange, mut get18, mut set18) = (vec![], vec![], vec![], vec![]);
    let mut plant_alone = vec![];
    for _ in 0..repeat {
        let mut l = Loop {
            plant: Fmu::new(&api, "plant", &pd.guid),
            ctrl: Fmu::new(&api, "controller", &cd.guid),
            plant_out: pd.vrs(&meas),
            ctrl_in: cd.vrs(&meas),
            ctrl_out: cd.vrs(&ctrl_out),
            ctrl_count: cd.vr("impulse_count"),
            plant_q: pd.vr("q_m"),
            plant_dv: pd.vrs(&names(&["dv"])),
            plant_count: pd.vr("impulse_count"),
            f_l: pd.vrs(&names(&["f_L"])),
            meas: [0.0; 18],
            out: [0.0; 12],
            f: [0.0; 3],
        };
        l.plant.exit_init();
        l.ctrl.exit_init();

        let started = Instant::now();
        let mut t = 0.0;
        for _ in 0..steps {
            l.exchange();
            l.plant.step(t, h);
            l.ctrl.step(t, h);
            t += h;
        }
        full.push(started.elapsed().as_secs_f64() / steps as f64 * 1e6);

        let started = Instant::now();
        for _ in 0..steps {
            l.exchange();
        }
        exchange.push(started.elapsed().as_secs_f64() / steps as f64 * 1e6);

        // The plant's side of the loop alone, with the last command held: what the output
        // refresh of the plant costs per step, without the controller's law.
        let (q, dv, count) = ([l.out[0]], [l.out[3], l.out[4], l.out[5]], l.ctrl.get_int(l.ctrl_count));
        let started = Instant::now();
        for _ in 0..steps {
            l.plant.get(&l.plant_out, &mut l.meas);
            l.plant.set(&[l.plant_q], &q);
            l.plant.set(&l.plant_dv, &dv);
            l.plant.set_int(l.plant_count, count);
            l.plant.get(&l.f_l, &mut l.f);
            l.plant.step(t, h);
            t += h;
        }
        plant_alone.push(started.elapsed().as_secs_f64() / steps as f64 * 1e6);

        let started = Instant::now();
        for _ in 0..steps {
            l.plant.get(&l.plant_out, &mut l.meas);
        }
        get18.push(started.elapsed().as_secs_f64() / steps as f64 * 1e9);

        let started = Instant::now();
        for _ in 0..steps {
            l.ctrl.set(&l.ctrl_in, &l.meas);
        }
        set18.push(started.elapsed().as_secs_f64() / steps as f64 * 1e9);
    }
    println!("fmi2 C ABI, {} ({steps} steps of {h} s, median of {repeat})", lib.display());
    println!("closed loop (exchange + 2 DoStep): {:.3} us/step", median(full));
    println!("exchange alone (11 get/set calls): {:.3} us/step", median(exchange));
    println!("plant alone (get, 3 sets, get f_L, DoStep): {:.3} us/step", median(plant_alone));
    println!("fmi2GetReal of 18 plant outputs, nothing to refresh: {:.1} ns/call", median(get18));
    println!("fmi2SetReal of 18 controller inputs: {:.1} ns/call", median(set18));
}
