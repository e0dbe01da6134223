//! The FMU's shared library, as both versions load it: opened with
//! libloading (RTLD_NOW | RTLD_LOCAL), its functions resolved once by the
//! version's binding (`super::fmi2::binding`, `super::fmi3::binding`) into
//! structs of raw function pointers; the status codes, the log context the
//! FMU's logger callback writes into, and FMU states.
//!
//! This file and the two version bindings are the only files of `cosim`'s
//! importer with `unsafe`.
//!
//! # Python FMUs (pythonfmu)
//!
//! pythonfmu binaries do not link libpython: they expect the host process to
//! provide its symbols (a Python interpreter does). To load one from this Rust
//! program, load libpython with global symbol visibility *before* opening the
//! FMU:
//!
//! ```no_run
//! cosim::import::preload_library(std::path::Path::new(
//!     "/usr/lib/x86_64-linux-gnu/libpython3.11.so.1.0",
//! ))?;
//! # Ok::<(), cosim::import::ImportError>(())
//! ```
//!
//! The exact file is printed by
//! `python3 -c "import sysconfig; print(sysconfig.get_config_var('LIBDIR'), sysconfig.get_config_var('INSTSONAME'))"`.

use std::collections::VecDeque;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicU64;
use std::sync::{Arc, Mutex};

use libloading::Library;

pub use super::fmi2::binding::RawCalls;
use super::model::FmiVersion;
use super::{fmi2, fmi3, ImportError, Interface};

/// A status as returned by the C functions (a C enum, an `int`): the same
/// codes in both versions (FMI 3.0 has no Pending).
pub(crate) type RawStatus = c_int;
/// A value reference.
pub(crate) type ValueReference = u32;
/// An FMU state pointer (`fmi2FMUstate`, `fmi3FMUState`).
pub(crate) type FmuStatePtr = *mut c_void;

/// The Error status, what a call of a function an interface lacks gives.
pub(crate) const STATUS_ERROR: RawStatus = 3;

/// The status of a call (`fmi2Status`, `fmi3Status`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Status {
    /// OK.
    Ok,
    /// Warning.
    Warning,
    /// Discard.
    Discard,
    /// Error.
    Error,
    /// Fatal.
    Fatal,
    /// `fmi2Pending` (FMI 2.0 only).
    Pending,
    /// A value outside the enum (a broken FMU).
    Invalid(i32),
}

impl Status {
    /// From the C value.
    pub fn from_raw(raw: RawStatus) -> Status {
        match raw {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            5 => Status::Pending,
            other => Status::Invalid(other),
        }
    }

    /// Its name in `version` (`fmi3Discard`); FMI 3.0 has no Pending, so a
    /// 5 from an FMI 3.0 FMU is an invalid status.
    pub fn name_in(self, version: FmiVersion) -> String {
        let p = version.prefix();
        match self {
            Status::Ok => format!("{p}OK"),
            Status::Warning => format!("{p}Warning"),
            Status::Discard => format!("{p}Discard"),
            Status::Error => format!("{p}Error"),
            Status::Fatal => format!("{p}Fatal"),
            Status::Pending if version == FmiVersion::Fmi2 => "fmi2Pending".into(),
            Status::Pending => "invalid status 5".into(),
            Status::Invalid(v) => format!("invalid status {v}"),
        }
    }

    /// Whether a call that returned `raw` gave its outputs (OK or Warning).
    pub(crate) fn gave_outputs(raw: RawStatus) -> bool {
        matches!(Status::from_raw(raw), Status::Ok | Status::Warning)
    }

    /// Its name for the FMI function `function` (by its prefix).
    pub(crate) fn named_for(self, function: &str) -> String {
        self.name_in(if function.starts_with("fmi3") { FmiVersion::Fmi3 } else { FmiVersion::Fmi2 })
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name_in(FmiVersion::Fmi2))
    }
}

/// Declares a function-pointer struct and its resolution from one list,
/// so that no function can be forgotten in either.
macro_rules! ffi_functions {
    ($(#[$meta:meta])* $name:ident, $(#[$list_meta:meta])* $list:ident, { $($field:ident : $symbol:literal => $ty:ty;)+ }) => {
        $(#[$meta])*
        #[allow(non_snake_case)]
        #[derive(Clone, Copy)]
        pub(crate) struct $name {
            $(pub(crate) $field: $ty,)+
        }

        $(#[$list_meta])*
        pub const $list: &[&str] = &[$($symbol),+];

        impl $name {
            /// Resolve every function; on failure, the names of all missing ones.
            ///
            /// # Safety
            /// `library` must be an FMI binary of the version these
            /// functions belong to: each symbol found is taken to have the
            /// C signature the standard gives it.
            pub(crate) unsafe fn resolve(library: &libloading::Library) -> Result<$name, Vec<&'static str>> {
                let mut missing = Vec::new();
                $(
                    let $field: Option<$ty> = {
                        // SAFETY: the caller guarantees the symbol, if present,
                        // has the standard signature `$ty`; copying the pointer
                        // out of the `Symbol` is sound because the struct is
                        // only used while the `Library` (kept in `Binding`,
                        // which every instance holds) is loaded.
                        let found = unsafe { library.get::<$ty>(concat!($symbol, "\0").as_bytes()) };
                        match found {
                            Ok(symbol) => Some(*symbol),
                            Err(_) => {
                                missing.push($symbol);
                                None
                            }
                        }
                    };
                )+
                match ($($field,)+) {
                    ($(Some($field),)+) => Ok($name { $($field,)+ }),
                    _ => Err(missing),
                }
            }
        }
    };
}
pub(crate) use ffi_functions;

/// The platform folder of this host in `version` and the library suffix:
/// FMI 2.0 `linux64`, `win64`, `darwin64`; FMI 3.0 `x86_64-linux`,
/// `aarch64-linux`, `x86_64-windows`, `aarch64-darwin`, ...
pub fn platform_of(version: FmiVersion) -> (String, &'static str) {
    let suffix = if cfg!(target_os = "linux") {
        "so"
    } else if cfg!(target_os = "macos") {
        "dylib"
    } else {
        "dll"
    };
    let folder = match version {
        FmiVersion::Fmi2 => if cfg!(target_os = "linux") {
            if cfg!(target_pointer_width = "64") {
                "linux64"
            } else {
                "linux32"
            }
        } else if cfg!(target_os = "macos") {
            "darwin64"
        } else if cfg!(target_pointer_width = "64") {
            "win64"
        } else {
            "win32"
        }
        .to_string(),
        FmiVersion::Fmi3 => {
            // Rust's names are FMI 3.0's: x86_64, aarch64, x86.
            let arch = std::env::consts::ARCH;
            let os = match std::env::consts::OS {
                "macos" => "darwin",
                other => other,
            };
            format!("{arch}-{os}")
        }
    };
    (folder, suffix)
}

/// The FMI 2.0 platform folder of this host, and the library suffix.
pub fn platform() -> (&'static str, &'static str) {
    if cfg!(target_os = "linux") {
        if cfg!(target_pointer_width = "64") {
            ("linux64", "so")
        } else {
            ("linux32", "so")
        }
    } else if cfg!(target_os = "macos") {
        ("darwin64", "dylib")
    } else if cfg!(target_pointer_width = "64") {
        ("win64", "dll")
    } else {
        ("win32", "dll")
    }
}

/// The functions of one version's binary.
pub(crate) enum Api {
    /// FMI 2.0.
    Fmi2(fmi2::binding::Api),
    /// FMI 3.0.
    Fmi3(fmi3::binding::Api),
}

/// A loaded FMU binary with its functions resolved: the ones both
/// interfaces need (all required) and those of each interface (each
/// complete or absent; an absent set keeps the names of its missing
/// functions for the error).
pub struct Binding {
    pub(crate) api: Api,
    path: PathBuf,
    version: FmiVersion,
    // Declared last so it is dropped (dlclose) after everything else; the
    // function pointers are only used by instances, which hold this
    // binding (an `Arc`) until they are freed.
    _library: Library,
}

impl fmt::Debug for Binding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Binding").field("path", &self.path).field("version", &self.version).finish_non_exhaustive()
    }
}

impl Binding {
    /// Load `<binaries_dir>/<platform>/<model_identifier>.<suffix>`, the
    /// platform folder of `version`. `fmu` is only used in error messages.
    /// `interfaces` are those the description declares with this model
    /// identifier: at least one of them must be complete in the binary.
    pub fn load(
        fmu: &Path,
        binaries_dir: &Path,
        model_identifier: &str,
        interfaces: &[Interface],
        version: FmiVersion,
    ) -> Result<Binding, ImportError> {
        let (platform, suffix) = platform_of(version);
        let path = binaries_dir.join(&platform).join(format!("{model_identifier}.{suffix}"));
        if !path.is_file() {
            let mut platforms: Vec<String> = std::fs::read_dir(binaries_dir)
                .map(|entries| {
                    entries
                        .filter_map(Result::ok)
                        .filter(|e| e.path().is_dir())
                        .map(|e| e.file_name().to_string_lossy().into_owned())
                        .collect()
                })
                .unwrap_or_default();
            platforms.sort();
            let expected = path
                .strip_prefix(binaries_dir.parent().unwrap_or(binaries_dir))
                .map(Path::to_path_buf)
                .unwrap_or_else(|_| path.clone());
            return Err(ImportError::MissingBinary { fmu: fmu.to_path_buf(), expected, platforms });
        }
        let binding = Binding::load_library(fmu, &path, version)?;
        if interfaces.iter().any(|&i| binding.offers(i)) {
            return Ok(binding);
        }
        let mut missing = Vec::new();
        for &i in interfaces {
            missing.extend_from_slice(binding.missing(i));
        }
        Err(ImportError::MissingSymbols {
            fmu: fmu.to_path_buf(),
            library: path,
            missing,
            needed_for: needed_for(interfaces),
        })
    }

    /// Load a binary of `version` by its path (the functions both
    /// interfaces need must all be there).
    pub fn load_library(fmu: &Path, path: &Path, version: FmiVersion) -> Result<Binding, ImportError> {
        let library = open_now(path).map_err(|source| {
            let text = source.to_string();
            let python = text.contains("undefined symbol: Py") || text.contains("undefined symbol: _Py");
            ImportError::LoadLibrary {
                fmu: fmu.to_path_buf(),
                library: path.to_path_buf(),
                hint: if python {
                    "this looks like a Python FMU (pythonfmu): its binary expects the host \
                     process to provide libpython. Call cosim::import::preload_library(<path to \
                     libpython3.X.so.1.0>) before opening it (find the file with: python3 -c \
                     \"import sysconfig; print(sysconfig.get_config_var('LIBDIR'), \
                     sysconfig.get_config_var('INSTSONAME'))\")"
                        .to_string()
                } else {
                    String::new()
                },
                source,
            }
        })?;
        let api = match version {
            FmiVersion::Fmi2 => Api::Fmi2(fmi2::binding::Api::resolve(fmu, path, &library)?),
            FmiVersion::Fmi3 => Api::Fmi3(fmi3::binding::Api::resolve(fmu, path, &library)?),
        };
        Ok(Binding { api, path: path.to_path_buf(), version, _library: library })
    }

    /// Path of the loaded binary.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The FMI version of the binary.
    pub fn version(&self) -> FmiVersion {
        self.version
    }

    /// Whether the binary exports every function of `interface`.
    pub fn offers(&self, interface: Interface) -> bool {
        self.missing(interface).is_empty()
    }

    /// The functions of `interface` the binary lacks (empty if complete).
    pub fn missing(&self, interface: Interface) -> &[&'static str] {
        match &self.api {
            Api::Fmi2(a) => a.missing(interface),
            Api::Fmi3(a) => a.missing(interface),
        }
    }
}

/// "Co-Simulation", "Model Exchange" or both, for error messages.
pub(crate) fn needed_for(interfaces: &[Interface]) -> String {
    interfaces.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(" or ")
}

/// Open with RTLD_NOW | RTLD_LOCAL: unresolved symbols fail here, with a
/// message, instead of aborting the process at the first call.
fn open_now(path: &Path) -> Result<Library, libloading::Error> {
    #[cfg(unix)]
    {
        use libloading::os::unix::{Library as UnixLibrary, RTLD_LOCAL, RTLD_NOW};
        // SAFETY: loading runs the library's initialisers. Loading an FMU's
        // binary is the purpose of this importer; the FMU is trusted to that
        // extent (as by every FMI importer).
        unsafe { UnixLibrary::open(Some(path), RTLD_NOW | RTLD_LOCAL) }.map(Library::from)
    }
    #[cfg(not(unix))]
    {
        // SAFETY: as above.
        unsafe { Library::new(path) }
    }
}

/// Load a shared library with global symbol visibility (RTLD_NOW |
/// RTLD_GLOBAL) and keep it loaded for the rest of the process, so that
/// libraries loaded later can use its symbols. Use it for libpython before
/// opening a pythonfmu FMU (see the module documentation).
pub fn preload_library(path: &Path) -> Result<(), ImportError> {
    #[cfg(unix)]
    {
        use libloading::os::unix::{Library as UnixLibrary, RTLD_GLOBAL, RTLD_NOW};
        // SAFETY: loading runs the library's initialisers; the caller names a
        // library it wants in the process (libpython), which is its purpose.
        let library = unsafe { UnixLibrary::open(Some(path), RTLD_NOW | RTLD_GLOBAL) }
            .map_err(|source| ImportError::Preload { library: path.to_path_buf(), source })?;
        // Deliberately never unloaded: later libraries may bind to it.
        std::mem::forget(library);
        Ok(())
    }
    #[cfg(not(unix))]
    {
        Err(ImportError::PreloadUnsupported { library: path.to_path_buf() })
    }
}

/// Copy a C string returned by the FMU (NULL -> None).
pub(crate) fn c_text(ptr: *const c_char) -> Option<String> {
    if ptr.is_null() {
        return None;
    }
    // SAFETY: non-NULL, and the FMI functions return NUL-terminated strings
    // that stay valid at least until the next call into the FMU; we copy it
    // before making any other call.
    Some(unsafe { CStr::from_ptr(ptr) }.to_string_lossy().into_owned())
}

// ------------------------------------------------------------------- logging

/// One message logged by an FMU instance (or by the importer about it).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogMessage {
    /// The instance name (FMI 2.0: as the FMU passed it).
    pub instance: String,
    /// The status it passed (its severity).
    pub status: Status,
    /// The log category (`cosim` for the importer's own notes).
    pub category: String,
    /// The formatted message.
    pub message: String,
    /// The FMI version of the instance (names the status: `fmi3Error`).
    pub version: FmiVersion,
}

impl fmt::Display for LogMessage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let status = self.status.name_in(self.version);
        write!(f, "[{}] {} [{}]: {}", self.instance, status, self.category, self.message)
    }
}

/// Receives every message of an instance. Called on the thread that called
/// into the FMU (or any thread the FMU logs from): keep it short.
pub type LogSink = Arc<dyn Fn(&LogMessage) + Send + Sync>;

/// The default sink: one line per message on stderr.
pub fn stderr_sink() -> LogSink {
    Arc::new(|m: &LogMessage| eprintln!("{m}"))
}

/// Rewrites an FMU's message (value-reference placeholders to names).
pub(crate) type Expander = Arc<dyn Fn(&str) -> String + Send + Sync>;

/// What the FMI 2.0 logger shim calls with a finished message.
type ForwardFn = extern "C" fn(*mut c_void, *const c_char, RawStatus, *const c_char, *const c_char);

/// Per-instance logging context: the instance environment of an FMI 3.0
/// instance and the `componentEnvironment` of an FMI 2.0 one point to it.
/// `#[repr(C)]` with the forwarder first, as `struct cosim_log_env` in
/// `csrc/logger.c` (the FMI 2.0 shim) expects.
#[repr(C)]
pub(crate) struct LogContext {
    forward: ForwardFn,
    expand: Option<Expander>,
    sink: Option<LogSink>,
    keep: usize,
    /// The instance name (FMI 3.0's logger does not pass it).
    pub(crate) instance: String,
    /// The FMI version of the instance.
    pub(crate) version: FmiVersion,
    recent: Mutex<VecDeque<LogMessage>>,
}

impl LogContext {
    /// A context of the instance `instance` that sends messages to `sink`
    /// (if any) and keeps the last `keep` of them for error reports.
    pub(crate) fn named(
        sink: Option<LogSink>,
        keep: usize,
        expand: Option<Expander>,
        instance: &str,
        version: FmiVersion,
    ) -> Arc<LogContext> {
        Arc::new(LogContext {
            forward: forward_log,
            expand,
            sink,
            keep,
            instance: instance.to_string(),
            version,
            recent: Mutex::new(VecDeque::with_capacity(keep.min(64))),
        })
    }

    /// Record a message: to the sink and to the recent list.
    pub(crate) fn record(&self, message: LogMessage) {
        if let Some(sink) = &self.sink {
            sink(&message);
        }
        if self.keep == 0 {
            return;
        }
        let mut recent = match self.recent.lock() {
            Ok(guard) => guard,
            Err(poisoned) => poisoned.into_inner(),
        };
        while recent.len() >= self.keep {
            recent.pop_front();
        }
        recent.push_back(message);
    }

    /// A message from the FMU: expanded, then recorded.
    pub(crate) fn receive(&self, instance: String, status: RawStatus, category: String, text: String) {
        let message = match &self.expand {
            Some(expand) => expand(&text),
            None => text,
        };
        self.record(LogMessage {
            instance,
            status: Status::from_raw(status),
            category,
            message,
            version: self.version,
        });
    }

    /// The kept messages, oldest first.
    pub(crate) fn recent(&self) -> Vec<LogMessage> {
        match self.recent.lock() {
            Ok(guard) => guard.iter().cloned().collect(),
            Err(poisoned) => poisoned.into_inner().iter().cloned().collect(),
        }
    }

    /// Remove and return the kept messages.
    pub(crate) fn take(&self) -> Vec<LogMessage> {
        match self.recent.lock() {
            Ok(mut guard) => guard.drain(..).collect(),
            Err(poisoned) => poisoned.into_inner().drain(..).collect(),
        }
    }

    /// The pointer the FMU gets as its environment: this context, only
    /// ever read through (the mutable parts are behind a Mutex). The
    /// context must outlive the instance. An `Arc`, not a `Box`, so that
    /// moving the owner does not assert uniqueness over the pointer the
    /// FMU holds.
    pub(crate) fn environment(self: &Arc<LogContext>) -> *mut c_void {
        Arc::as_ptr(self).cast_mut().cast()
    }
}

/// Called by the FMI 2.0 C shim with the formatted message.
extern "C" fn forward_log(
    env: *mut c_void,
    instance: *const c_char,
    status: RawStatus,
    category: *const c_char,
    message: *const c_char,
) {
    // No panic may unwind into the FMU's C code.
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: the shim only calls us with the componentEnvironment we
        // passed to fmi2Instantiate, an `Arc<LogContext>` that the
        // RawInstance keeps alive until after fmi2FreeInstance; we only take
        // a shared reference (the mutable parts are behind a Mutex).
        let context = unsafe { &*env.cast::<LogContext>() };
        context.receive(
            c_text(instance).unwrap_or_default(),
            status,
            c_text(category).unwrap_or_default(),
            c_text(message).unwrap_or_default(),
        );
    }));
}

// --------------------------------------------------------- shared by instances

/// A saved FMU state. It belongs to the instance that made it and must be
/// given back to that instance's `free_fmu_state`; dropped without that, it
/// leaks (the FMU's memory cannot be freed without it).
#[derive(Debug)]
pub struct FmuState {
    pub(crate) ptr: FmuStatePtr,
    pub(crate) owner: u64,
}

impl FmuState {
    /// The state an FMU stored at `ptr` for the instance `owner`; `None`
    /// if it gave NULL.
    pub(crate) fn made(ptr: FmuStatePtr, owner: u64) -> Option<FmuState> {
        (!ptr.is_null()).then_some(FmuState { ptr, owner })
    }
}

/// The next instance id (FMU states name their owner by it).
pub(crate) static NEXT_INSTANCE_ID: AtomicU64 = AtomicU64::new(1);

/// Length check shared by the get/set functions: the FMU reads or writes
/// `vrs.len()` values, so every buffer must have exactly that many.
pub(crate) fn same_length(function: &'static str, vrs: usize, values: usize) -> Result<(), ImportError> {
    if vrs == values {
        Ok(())
    } else {
        Err(ImportError::LengthMismatch { function, value_references: vrs, values })
    }
}

/// The C strings a call needs: converts `&str`s, refusing interior NULs
/// (the index of the first offender).
pub(crate) fn c_strings<'a>(values: impl IntoIterator<Item = &'a str>) -> Result<Vec<CString>, usize> {
    values.into_iter().enumerate().map(|(i, s)| CString::new(s).map_err(|_| i)).collect()
}

/// The pointers of `strings`, valid while `strings` lives (what a call that
/// takes an array of C strings is given).
pub(crate) fn c_pointers(strings: &[CString]) -> Vec<*const c_char> {
    strings.iter().map(|c| c.as_ptr()).collect()
}

/// The functions of `interface` a binary lacks (empty if complete), of its
/// resolved Co-Simulation and Model Exchange functions.
pub(crate) fn missing_of<'a, C, M>(
    interface: Interface,
    cs: &'a Result<C, Vec<&'static str>>,
    me: &'a Result<M, Vec<&'static str>>,
) -> &'a [&'static str] {
    match (interface, cs, me) {
        (Interface::CoSimulation, Err(m), _) | (Interface::ModelExchange, _, Err(m)) => m,
        _ => &[],
    }
}

/// The error of a binary (`library` of the FMU `fmu`) that lacks some of
/// the functions both interfaces need.
pub(crate) fn missing_common(fmu: &Path, library: &Path, missing: Vec<&'static str>) -> ImportError {
    ImportError::MissingSymbols {
        fmu: fmu.to_path_buf(),
        library: library.to_path_buf(),
        missing,
        needed_for: "both interfaces".into(),
    }
}

/// The error of a binary whose `function` gave `found` (NULL: `None`), not
/// the version `expected`.
pub(crate) fn wrong_version(
    fmu: &Path,
    library: &Path,
    function: &'static str,
    expected: &'static str,
    found: Option<String>,
) -> ImportError {
    ImportError::WrongVersion {
        fmu: fmu.to_path_buf(),
        library: library.to_path_buf(),
        function,
        expected,
        found: found.unwrap_or_else(|| "(NULL)".into()),
    }
}

/// Refuses a state made by another instance.
pub(crate) fn own(id: u64, state: &FmuState, function: &'static str, instance: &str) -> Result<(), ImportError> {
    if state.owner == id {
        Ok(())
    } else {
        Err(ImportError::ForeignState { instance: instance.to_string(), function })
    }
}
