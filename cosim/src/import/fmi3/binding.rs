//! The FMI 3.0 binding: the FMI 3.0 functions ftt calls resolved once into
//! structs of raw function pointers, the logger callback (FMI 3.0's is not
//! variadic: a Rust `extern "C"` function, no C shim), and the FFI calls on
//! one instance (`RawInstance`). Status interpretation is left to the safe
//! [`crate::import::Instance`].
//!
//! Required at load: the functions every interface needs (the typed
//! get/set of every type but Clock, initialization, event mode,
//! configuration mode, reset, FMU states, directional derivatives,
//! `fmi3UpdateDiscreteStates`), and those of each interface offered. The
//! ones ftt never calls (clocks and their intervals, adjoint derivatives,
//! variable dependencies, output derivatives, `fmi3EvaluateDiscreteStates`,
//! Scheduled Execution) are not looked up, so an FMU that lacks them still
//! loads.
//!
//! `fmi3Boolean` is C `bool`: values the master passes are Rust `bool`s
//! (the same ABI); values the FMU writes are read as bytes (`!= 0`), so
//! that a byte other than 0 or 1 cannot make an invalid `bool`.

use std::ffi::{c_char, c_void, CStr, CString};
use std::path::Path;
use std::sync::atomic::Ordering;
use std::sync::Arc;

use libloading::Library;

use crate::import::binding::{
    c_pointers, c_text, ffi_functions, missing_common, missing_of, own, wrong_version, Binding, FmuState, FmuStatePtr,
    LogContext, RawStatus, Status, ValueReference, NEXT_INSTANCE_ID, STATUS_ERROR,
};
use crate::import::{ImportError, Interface};

/// `fmi3Instance`.
pub(crate) type Handle = *mut c_void;
/// An `fmi3Boolean` the FMU writes (C `bool`, read as a byte).
type OutBool = u8;

/// `fmi3LogMessageCallback`.
type LogMessageFn = extern "C" fn(*mut c_void, RawStatus, *const c_char, *const c_char);
/// `fmi3IntermediateUpdateCallback` (never passed: Basic Co-Simulation).
type IntermediateUpdateFn = extern "C" fn(*mut c_void, f64, bool, bool, bool, bool, *mut OutBool, *mut f64);

macro_rules! get_set_types {
    ($($get:ident $get_sym:literal $set:ident $set_sym:literal $t:ty;)+) => {
        ffi_functions! {
            /// The FMI 3.0 functions every interface needs.
            CommonFunctions,
            /// Names of the FMI 3.0 functions needed by every interface,
            /// resolved at load (all required).
            FMI3_COMMON_FUNCTIONS,
        {
            get_version: "fmi3GetVersion" => unsafe extern "C" fn() -> *const c_char;
            set_debug_logging: "fmi3SetDebugLogging" =>
                unsafe extern "C" fn(Handle, bool, usize, *const *const c_char) -> RawStatus;
            free_instance: "fmi3FreeInstance" => unsafe extern "C" fn(Handle);
            enter_initialization_mode: "fmi3EnterInitializationMode" =>
                unsafe extern "C" fn(Handle, bool, f64, f64, bool, f64) -> RawStatus;
            exit_initialization_mode: "fmi3ExitInitializationMode" => unsafe extern "C" fn(Handle) -> RawStatus;
            enter_event_mode: "fmi3EnterEventMode" => unsafe extern "C" fn(Handle) -> RawStatus;
            terminate: "fmi3Terminate" => unsafe extern "C" fn(Handle) -> RawStatus;
            reset: "fmi3Reset" => unsafe extern "C" fn(Handle) -> RawStatus;
            $(
                $get: $get_sym => unsafe extern "C" fn(Handle, *const ValueReference, usize, *mut $t, usize) -> RawStatus;
                $set: $set_sym => unsafe extern "C" fn(Handle, *const ValueReference, usize, *const $t, usize) -> RawStatus;
            )+
            get_boolean: "fmi3GetBoolean" =>
                unsafe extern "C" fn(Handle, *const ValueReference, usize, *mut OutBool, usize) -> RawStatus;
            set_boolean: "fmi3SetBoolean" =>
                unsafe extern "C" fn(Handle, *const ValueReference, usize, *const bool, usize) -> RawStatus;
            get_string: "fmi3GetString" =>
                unsafe extern "C" fn(Handle, *const ValueReference, usize, *mut *const c_char, usize) -> RawStatus;
            set_string: "fmi3SetString" =>
                unsafe extern "C" fn(Handle, *const ValueReference, usize, *const *const c_char, usize) -> RawStatus;
            get_binary: "fmi3GetBinary" => unsafe extern "C" fn(
                Handle, *const ValueReference, usize, *mut usize, *mut *const u8, usize) -> RawStatus;
            set_binary: "fmi3SetBinary" => unsafe extern "C" fn(
                Handle, *const ValueReference, usize, *const usize, *const *const u8, usize) -> RawStatus;
            get_fmu_state: "fmi3GetFMUState" => unsafe extern "C" fn(Handle, *mut FmuStatePtr) -> RawStatus;
            set_fmu_state: "fmi3SetFMUState" => unsafe extern "C" fn(Handle, FmuStatePtr) -> RawStatus;
            free_fmu_state: "fmi3FreeFMUState" => unsafe extern "C" fn(Handle, *mut FmuStatePtr) -> RawStatus;
            serialized_fmu_state_size: "fmi3SerializedFMUStateSize" =>
                unsafe extern "C" fn(Handle, FmuStatePtr, *mut usize) -> RawStatus;
            serialize_fmu_state: "fmi3SerializeFMUState" =>
                unsafe extern "C" fn(Handle, FmuStatePtr, *mut u8, usize) -> RawStatus;
            deserialize_fmu_state: "fmi3DeserializeFMUState" =>
                unsafe extern "C" fn(Handle, *const u8, usize, *mut FmuStatePtr) -> RawStatus;
            get_directional_derivative: "fmi3GetDirectionalDerivative" => unsafe extern "C" fn(
                Handle, *const ValueReference, usize, *const ValueReference, usize,
                *const f64, usize, *mut f64, usize) -> RawStatus;
            enter_configuration_mode: "fmi3EnterConfigurationMode" => unsafe extern "C" fn(Handle) -> RawStatus;
            exit_configuration_mode: "fmi3ExitConfigurationMode" => unsafe extern "C" fn(Handle) -> RawStatus;
            update_discrete_states: "fmi3UpdateDiscreteStates" => unsafe extern "C" fn(
                Handle, *mut OutBool, *mut OutBool, *mut OutBool, *mut OutBool, *mut OutBool, *mut f64) -> RawStatus;
        }
        }

        impl RawInstance {
            $(
                #[doc = concat!("`", $get_sym, "` (`values.len()` is nValues: every element of every variable).")]
                pub(crate) fn $get(&mut self, vrs: &[u32], values: &mut [$t]) -> RawStatus {
                    // SAFETY: `vrs` holds `vrs.len()` value references and
                    // `values` room for `values.len()` values, the counts
                    // passed; the FMU writes at most nValues values.
                    unsafe { (self.f.$get)(self.handle, vrs.as_ptr(), vrs.len(), values.as_mut_ptr(), values.len()) }
                }
                #[doc = concat!("`", $set_sym, "` (`values.len()` is nValues).")]
                pub(crate) fn $set(&mut self, vrs: &[u32], values: &[$t]) -> RawStatus {
                    // SAFETY: both buffers hold the counts passed.
                    unsafe { (self.f.$set)(self.handle, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) }
                }
            )+
        }
    };
}

get_set_types! {
    get_float32 "fmi3GetFloat32" set_float32 "fmi3SetFloat32" f32;
    get_float64 "fmi3GetFloat64" set_float64 "fmi3SetFloat64" f64;
    get_int8 "fmi3GetInt8" set_int8 "fmi3SetInt8" i8;
    get_uint8 "fmi3GetUInt8" set_uint8 "fmi3SetUInt8" u8;
    get_int16 "fmi3GetInt16" set_int16 "fmi3SetInt16" i16;
    get_uint16 "fmi3GetUInt16" set_uint16 "fmi3SetUInt16" u16;
    get_int32 "fmi3GetInt32" set_int32 "fmi3SetInt32" i32;
    get_uint32 "fmi3GetUInt32" set_uint32 "fmi3SetUInt32" u32;
    get_int64 "fmi3GetInt64" set_int64 "fmi3SetInt64" i64;
    get_uint64 "fmi3GetUInt64" set_uint64 "fmi3SetUInt64" u64;
}

ffi_functions! {
    /// The functions of Co-Simulation.
    CsFunctions,
    /// Names of the FMI 3.0 Co-Simulation functions ftt needs.
    FMI3_CS_FUNCTIONS,
{
    instantiate: "fmi3InstantiateCoSimulation" => unsafe extern "C" fn(
        *const c_char, *const c_char, *const c_char, bool, bool, bool, bool,
        *const ValueReference, usize, *mut c_void, LogMessageFn, Option<IntermediateUpdateFn>) -> Handle;
    do_step: "fmi3DoStep" => unsafe extern "C" fn(
        Handle, f64, f64, bool, *mut OutBool, *mut OutBool, *mut OutBool, *mut f64) -> RawStatus;
    enter_step_mode: "fmi3EnterStepMode" => unsafe extern "C" fn(Handle) -> RawStatus;
}
}

ffi_functions! {
    /// The functions of Model Exchange.
    MeFunctions,
    /// Names of the FMI 3.0 Model Exchange functions ftt needs.
    FMI3_ME_FUNCTIONS,
{
    instantiate: "fmi3InstantiateModelExchange" => unsafe extern "C" fn(
        *const c_char, *const c_char, *const c_char, bool, bool, *mut c_void, LogMessageFn) -> Handle;
    enter_continuous_time_mode: "fmi3EnterContinuousTimeMode" => unsafe extern "C" fn(Handle) -> RawStatus;
    completed_integrator_step: "fmi3CompletedIntegratorStep" =>
        unsafe extern "C" fn(Handle, bool, *mut OutBool, *mut OutBool) -> RawStatus;
    set_time: "fmi3SetTime" => unsafe extern "C" fn(Handle, f64) -> RawStatus;
    set_continuous_states: "fmi3SetContinuousStates" => unsafe extern "C" fn(Handle, *const f64, usize) -> RawStatus;
    get_continuous_state_derivatives: "fmi3GetContinuousStateDerivatives" =>
        unsafe extern "C" fn(Handle, *mut f64, usize) -> RawStatus;
    get_event_indicators: "fmi3GetEventIndicators" => unsafe extern "C" fn(Handle, *mut f64, usize) -> RawStatus;
    get_continuous_states: "fmi3GetContinuousStates" => unsafe extern "C" fn(Handle, *mut f64, usize) -> RawStatus;
    get_nominals_of_continuous_states: "fmi3GetNominalsOfContinuousStates" =>
        unsafe extern "C" fn(Handle, *mut f64, usize) -> RawStatus;
    get_number_of_event_indicators: "fmi3GetNumberOfEventIndicators" =>
        unsafe extern "C" fn(Handle, *mut usize) -> RawStatus;
    get_number_of_continuous_states: "fmi3GetNumberOfContinuousStates" =>
        unsafe extern "C" fn(Handle, *mut usize) -> RawStatus;
}
}

/// `fmi3Status f(fmi3Instance, fmi3Float64[], size_t)`: the vector getters
/// of Model Exchange.
type GetVectorFn = unsafe extern "C" fn(Handle, *mut f64, usize) -> RawStatus;

/// The FMI 3.0 functions of one binary.
pub(crate) struct Api {
    pub(crate) common: CommonFunctions,
    pub(crate) cs: Result<CsFunctions, Vec<&'static str>>,
    pub(crate) me: Result<MeFunctions, Vec<&'static str>>,
}

impl Api {
    /// Resolves the functions of `library` (the binary at `path` of the FMU
    /// `fmu`) and checks `fmi3GetVersion`.
    pub(crate) fn resolve(fmu: &Path, path: &Path, library: &Library) -> Result<Api, ImportError> {
        // SAFETY: the file is the binary of an FMI 3.0 FMU (we import it as
        // one); FMI 3.0 fixes the C signature of every symbol resolved.
        let common =
            unsafe { CommonFunctions::resolve(library) }.map_err(|missing| missing_common(fmu, path, missing))?;
        // SAFETY: as above, for the functions of each interface.
        let cs = unsafe { CsFunctions::resolve(library) };
        // SAFETY: as above.
        let me = unsafe { MeFunctions::resolve(library) };
        // SAFETY: fmi3GetVersion takes no argument and returns a pointer to a
        // static NUL-terminated string (or NULL, checked in c_text).
        let version = c_text(unsafe { (common.get_version)() });
        // "3.0", or a later 3.x: the same ABI.
        if !version.as_deref().is_some_and(|v| v == "3.0" || v.starts_with("3.")) {
            return Err(wrong_version(fmu, path, "fmi3GetVersion", "3.0", version));
        }
        Ok(Api { common, cs, me })
    }

    /// The functions of `interface` the binary lacks (empty if complete).
    pub(crate) fn missing(&self, interface: Interface) -> &[&'static str] {
        missing_of(interface, &self.cs, &self.me)
    }
}

/// The FMU's log messages: `fmi3LogMessageCallback`.
extern "C" fn log_message(env: *mut c_void, status: RawStatus, category: *const c_char, message: *const c_char) {
    // No panic may unwind into the FMU's C code.
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: the FMU only calls us with the instanceEnvironment we passed
        // at instantiation, an `Arc<LogContext>` that the RawInstance keeps
        // alive until after fmi3FreeInstance; we only take a shared
        // reference (the mutable parts are behind a Mutex).
        let context = unsafe { &*env.cast::<LogContext>() };
        context.receive(
            context.instance.clone(),
            status,
            c_text(category).unwrap_or_default(),
            c_text(message).unwrap_or_default(),
        );
    }));
}

/// What `fmi3DoStep` reported besides its status.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct StepFlags {
    pub(crate) event_handling_needed: bool,
    pub(crate) terminate_simulation: bool,
    pub(crate) early_return: bool,
    pub(crate) last_successful_time: f64,
}

/// What `fmi3UpdateDiscreteStates` reported besides its status.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct UpdateFlags {
    pub(crate) discrete_states_need_update: bool,
    pub(crate) terminate_simulation: bool,
    pub(crate) nominals_changed: bool,
    pub(crate) values_changed: bool,
    pub(crate) next_event_time: Option<f64>,
}

/// An instantiated FMI 3.0 instance with the FFI calls on it. It owns what
/// the FMU may use while the instance lives: the log context and the
/// library (`Arc<Binding>`); `Drop` frees the instance before them.
pub(crate) struct RawInstance {
    handle: Handle,
    pub(crate) id: u64,
    f: CommonFunctions,
    cs: Option<CsFunctions>,
    me: Option<MeFunctions>,
    string_scratch: Vec<*const c_char>,
    binary_scratch: Vec<*const u8>,
    size_scratch: Vec<usize>,
    // Field order = drop order, after `Drop::drop` freed the instance.
    context: Arc<LogContext>,
    _binding: Arc<Binding>,
}

// SAFETY: an FMI 3.0 instance may be called from any thread as long as calls
// are not concurrent; every FFI method takes `&mut self`, so they never are.
// The log context is synchronised (Mutex) and its sink is `Send + Sync`.
unsafe impl Send for RawInstance {}

impl RawInstance {
    /// `fmi3InstantiateCoSimulation` (Basic Co-Simulation: no event mode,
    /// no early return, no intermediate update) or
    /// `fmi3InstantiateModelExchange`. On failure (NULL, or a binding of
    /// another version or without the interface) gives the context back.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn instantiate(
        binding: Arc<Binding>,
        interface: Interface,
        name: &CStr,
        token: &CStr,
        resource_path: &CStr,
        visible: bool,
        logging_on: bool,
        context: Arc<LogContext>,
    ) -> Result<RawInstance, Arc<LogContext>> {
        let crate::import::binding::Api::Fmi3(api) = &binding.api else { return Err(context) };
        let (f, cs, me) = (api.common, api.cs.as_ref().ok().copied(), api.me.as_ref().ok().copied());
        let env = context.environment();
        let handle = match (interface, cs, me) {
            // SAFETY: the strings are NUL-terminated and live across the
            // call; `env` is the context, a heap allocation owned by the
            // RawInstance, which frees the instance before releasing it;
            // no intermediate variables (NULL, 0) and no intermediate-update
            // callback; the library is kept alive by `binding`.
            (Interface::CoSimulation, Some(cs), _) => unsafe {
                (cs.instantiate)(
                    name.as_ptr(),
                    token.as_ptr(),
                    resource_path.as_ptr(),
                    visible,
                    logging_on,
                    false,
                    false,
                    std::ptr::null(),
                    0,
                    env,
                    log_message,
                    None,
                )
            },
            // SAFETY: as above.
            (Interface::ModelExchange, _, Some(me)) => unsafe {
                (me.instantiate)(
                    name.as_ptr(),
                    token.as_ptr(),
                    resource_path.as_ptr(),
                    visible,
                    logging_on,
                    env,
                    log_message,
                )
            },
            _ => std::ptr::null_mut(),
        };
        if handle.is_null() {
            return Err(context);
        }
        Ok(RawInstance {
            handle,
            id: NEXT_INSTANCE_ID.fetch_add(1, Ordering::Relaxed),
            f,
            cs,
            me,
            string_scratch: Vec::new(),
            binary_scratch: Vec::new(),
            size_scratch: Vec::new(),
            context,
            _binding: binding,
        })
    }

    /// The log context (messages of this instance).
    pub(crate) fn context(&self) -> &LogContext {
        &self.context
    }

    fn simple(&mut self, f: unsafe extern "C" fn(Handle) -> RawStatus) -> RawStatus {
        // SAFETY: `f` is one of this library's `fmi3Status f(fmi3Instance)`
        // functions (see the callers); the instance is live.
        unsafe { f(self.handle) }
    }

    /// `fmi3SetDebugLogging`.
    pub(crate) fn set_debug_logging(&mut self, on: bool, categories: &[CString]) -> RawStatus {
        let pointers = c_pointers(categories);
        // SAFETY: `pointers` holds `len` NUL-terminated strings owned by
        // `categories`, alive across the call; the instance is live.
        unsafe { (self.f.set_debug_logging)(self.handle, on, pointers.len(), pointers.as_ptr()) }
    }

    /// `fmi3EnterInitializationMode`.
    pub(crate) fn enter_initialization_mode(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> RawStatus {
        // SAFETY: plain values; the instance is live.
        unsafe {
            (self.f.enter_initialization_mode)(
                self.handle,
                tolerance.is_some(),
                tolerance.unwrap_or(0.0),
                start_time,
                stop_time.is_some(),
                stop_time.unwrap_or(0.0),
            )
        }
    }

    /// `fmi3ExitInitializationMode`.
    pub(crate) fn exit_initialization_mode(&mut self) -> RawStatus {
        self.simple(self.f.exit_initialization_mode)
    }

    /// `fmi3EnterEventMode`.
    pub(crate) fn enter_event_mode(&mut self) -> RawStatus {
        self.simple(self.f.enter_event_mode)
    }

    /// `fmi3Terminate`.
    pub(crate) fn terminate(&mut self) -> RawStatus {
        self.simple(self.f.terminate)
    }

    /// `fmi3Reset`.
    pub(crate) fn reset(&mut self) -> RawStatus {
        self.simple(self.f.reset)
    }

    /// `fmi3EnterConfigurationMode`.
    pub(crate) fn enter_configuration_mode(&mut self) -> RawStatus {
        self.simple(self.f.enter_configuration_mode)
    }

    /// `fmi3ExitConfigurationMode`.
    pub(crate) fn exit_configuration_mode(&mut self) -> RawStatus {
        self.simple(self.f.exit_configuration_mode)
    }

    /// `fmi3GetBoolean` into bytes (0 false, any other true).
    pub(crate) fn get_boolean(&mut self, vrs: &[u32], values: &mut [u8]) -> RawStatus {
        // SAFETY: `values` has room for `values.len()` C bools (one byte
        // each), the nValues passed.
        unsafe { (self.f.get_boolean)(self.handle, vrs.as_ptr(), vrs.len(), values.as_mut_ptr(), values.len()) }
    }

    /// `fmi3SetBoolean`.
    pub(crate) fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> RawStatus {
        // SAFETY: Rust `bool` has the layout and values of C `bool`; both
        // buffers hold the counts passed.
        unsafe { (self.f.set_boolean)(self.handle, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) }
    }

    /// `fmi3GetString`, copied into `values` (nValues = `values.len()`).
    /// Also returns the index of the first NULL string (read as empty).
    pub(crate) fn get_string(&mut self, vrs: &[u32], values: &mut [String]) -> (RawStatus, Option<usize>) {
        self.string_scratch.clear();
        self.string_scratch.resize(values.len(), std::ptr::null());
        // SAFETY: the pointer buffer holds nValues places; `vrs` its count.
        let raw = unsafe {
            (self.f.get_string)(self.handle, vrs.as_ptr(), vrs.len(), self.string_scratch.as_mut_ptr(), values.len())
        };
        let mut null_at = None;
        if Status::gave_outputs(raw) {
            for (i, (out, &p)) in values.iter_mut().zip(&self.string_scratch).enumerate() {
                out.clear();
                if p.is_null() {
                    null_at.get_or_insert(i);
                    continue;
                }
                // SAFETY: non-NULL; FMI 3.0 keeps the strings valid until the
                // next call into the FMU, and we copy them before that.
                out.push_str(&unsafe { CStr::from_ptr(p) }.to_string_lossy());
            }
        }
        (raw, null_at)
    }

    /// `fmi3SetString` (nValues = `values.len()`).
    pub(crate) fn set_string(&mut self, vrs: &[u32], values: &[CString]) -> RawStatus {
        let pointers = c_pointers(values);
        // SAFETY: `pointers` holds nValues NUL-terminated strings owned by
        // `values`, alive across the call (the FMU must copy them).
        unsafe { (self.f.set_string)(self.handle, vrs.as_ptr(), vrs.len(), pointers.as_ptr(), pointers.len()) }
    }

    /// `fmi3GetBinary`, copied into `values` (nValues = `values.len()`).
    /// Also returns the index of the first NULL value with a non-zero size
    /// (read as empty).
    pub(crate) fn get_binary(&mut self, vrs: &[u32], values: &mut [Vec<u8>]) -> (RawStatus, Option<usize>) {
        let n = values.len();
        self.binary_scratch.clear();
        self.binary_scratch.resize(n, std::ptr::null());
        self.size_scratch.clear();
        self.size_scratch.resize(n, 0);
        // SAFETY: both out-buffers hold nValues places; `vrs` its count.
        let raw = unsafe {
            (self.f.get_binary)(
                self.handle,
                vrs.as_ptr(),
                vrs.len(),
                self.size_scratch.as_mut_ptr(),
                self.binary_scratch.as_mut_ptr(),
                n,
            )
        };
        let mut null_at = None;
        if Status::gave_outputs(raw) {
            for (i, out) in values.iter_mut().enumerate() {
                out.clear();
                let (p, size) = (self.binary_scratch[i], self.size_scratch[i]);
                if size == 0 {
                    continue;
                }
                if p.is_null() {
                    null_at.get_or_insert(i);
                    continue;
                }
                // SAFETY: non-NULL with `size` bytes the FMU says it holds;
                // FMI 3.0 keeps them valid until the next call into the FMU,
                // and we copy them before that.
                out.extend_from_slice(unsafe { std::slice::from_raw_parts(p, size) });
            }
        }
        (raw, null_at)
    }

    /// `fmi3SetBinary` (nValues = `values.len()`).
    pub(crate) fn set_binary(&mut self, vrs: &[u32], values: &[&[u8]]) -> RawStatus {
        let pointers: Vec<*const u8> = values.iter().map(|b| b.as_ptr()).collect();
        let sizes: Vec<usize> = values.iter().map(|b| b.len()).collect();
        // SAFETY: `pointers` and `sizes` describe nValues byte buffers owned
        // by `values`, alive across the call (the FMU must copy them).
        unsafe {
            (self.f.set_binary)(self.handle, vrs.as_ptr(), vrs.len(), sizes.as_ptr(), pointers.as_ptr(), values.len())
        }
    }

    /// `fmi3DoStep(t, h, noSetFMUStatePriorToCurrentPoint)` and its flags.
    pub(crate) fn do_step(&mut self, t: f64, h: f64, no_set_prior: bool) -> (RawStatus, StepFlags) {
        let Some(f) = self.cs.map(|c| c.do_step) else { return (STATUS_ERROR, StepFlags::default()) };
        let (mut event, mut terminate, mut early) = (0u8, 0u8, 0u8);
        let mut last = t + h;
        // SAFETY: plain values and four valid out-places; the instance is live.
        let raw = unsafe { f(self.handle, t, h, no_set_prior, &mut event, &mut terminate, &mut early, &mut last) };
        let flags = StepFlags {
            event_handling_needed: event != 0,
            terminate_simulation: terminate != 0,
            early_return: early != 0,
            last_successful_time: last,
        };
        (raw, flags)
    }

    /// `fmi3EnterStepMode`.
    pub(crate) fn enter_step_mode(&mut self) -> RawStatus {
        match self.cs.map(|c| c.enter_step_mode) {
            Some(f) => self.simple(f),
            None => STATUS_ERROR,
        }
    }

    /// `fmi3GetDirectionalDerivative` (seed and sensitivity sized by their
    /// buffers: every element of the knowns and unknowns).
    pub(crate) fn get_directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> RawStatus {
        // SAFETY: each pointer/length pair matches its buffer.
        unsafe {
            (self.f.get_directional_derivative)(
                self.handle,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                seed.len(),
                sensitivity.as_mut_ptr(),
                sensitivity.len(),
            )
        }
    }

    /// `fmi3UpdateDiscreteStates` and its flags.
    pub(crate) fn update_discrete_states(&mut self) -> (RawStatus, UpdateFlags) {
        let (mut need, mut terminate, mut nominals, mut values, mut defined) = (0u8, 0u8, 0u8, 0u8, 0u8);
        let mut next = 0.0;
        // SAFETY: six valid out-places; the instance is live.
        let raw = unsafe {
            (self.f.update_discrete_states)(
                self.handle,
                &mut need,
                &mut terminate,
                &mut nominals,
                &mut values,
                &mut defined,
                &mut next,
            )
        };
        let flags = UpdateFlags {
            discrete_states_need_update: need != 0,
            terminate_simulation: terminate != 0,
            nominals_changed: nominals != 0,
            values_changed: values != 0,
            next_event_time: (defined != 0).then_some(next),
        };
        (raw, flags)
    }

    // ------------------------------------------------ Model Exchange calls
    // Each returns fmi3Error when the binding lacks the ME functions (the
    // safe layer only makes ME instances of bindings that offer them).

    /// `fmi3EnterContinuousTimeMode`.
    pub(crate) fn enter_continuous_time_mode(&mut self) -> RawStatus {
        match self.me.map(|m| m.enter_continuous_time_mode) {
            Some(f) => self.simple(f),
            None => STATUS_ERROR,
        }
    }

    /// `fmi3CompletedIntegratorStep`: (status, enterEventMode, terminateSimulation).
    pub(crate) fn completed_integrator_step(&mut self, no_set_prior: bool) -> (RawStatus, bool, bool) {
        let Some(f) = self.me.map(|m| m.completed_integrator_step) else { return (STATUS_ERROR, false, false) };
        let (mut enter, mut terminate) = (0u8, 0u8);
        // SAFETY: both out-pointers are valid places for one C bool; the
        // instance is live.
        let raw = unsafe { f(self.handle, no_set_prior, &mut enter, &mut terminate) };
        (raw, enter != 0, terminate != 0)
    }

    /// `fmi3SetTime`.
    pub(crate) fn set_time(&mut self, time: f64) -> RawStatus {
        let Some(f) = self.me.map(|m| m.set_time) else { return STATUS_ERROR };
        // SAFETY: a plain value; the instance is live.
        unsafe { f(self.handle, time) }
    }

    /// `fmi3SetContinuousStates` (n = `x.len()`).
    pub(crate) fn set_continuous_states(&mut self, x: &[f64]) -> RawStatus {
        let Some(f) = self.me.map(|m| m.set_continuous_states) else { return STATUS_ERROR };
        // SAFETY: `x` holds exactly `x.len()` values, the count passed.
        unsafe { f(self.handle, x.as_ptr(), x.len()) }
    }

    /// One of the `fmi3Get...(instance, fmi3Float64[], size_t n)` ME
    /// functions into `out` (n = `out.len()`).
    fn get_vector(&mut self, pick: fn(&MeFunctions) -> GetVectorFn, out: &mut [f64]) -> RawStatus {
        let Some(f) = self.me.as_ref().map(pick) else { return STATUS_ERROR };
        // SAFETY: `out` has room for exactly `out.len()` values, the count
        // passed; `f` is one of this library's getters of that signature.
        unsafe { f(self.handle, out.as_mut_ptr(), out.len()) }
    }

    /// `fmi3GetContinuousStateDerivatives`.
    pub(crate) fn get_derivatives(&mut self, out: &mut [f64]) -> RawStatus {
        self.get_vector(|m| m.get_continuous_state_derivatives, out)
    }

    /// `fmi3GetEventIndicators`.
    pub(crate) fn get_event_indicators(&mut self, out: &mut [f64]) -> RawStatus {
        self.get_vector(|m| m.get_event_indicators, out)
    }

    /// `fmi3GetContinuousStates`.
    pub(crate) fn get_continuous_states(&mut self, out: &mut [f64]) -> RawStatus {
        self.get_vector(|m| m.get_continuous_states, out)
    }

    /// `fmi3GetNominalsOfContinuousStates`.
    pub(crate) fn get_nominals_of_continuous_states(&mut self, out: &mut [f64]) -> RawStatus {
        self.get_vector(|m| m.get_nominals_of_continuous_states, out)
    }

    /// `fmi3GetNumberOfContinuousStates` / `fmi3GetNumberOfEventIndicators`.
    pub(crate) fn get_number(&mut self, event_indicators: bool) -> (RawStatus, usize) {
        let f = self.me.map(|m| {
            if event_indicators {
                m.get_number_of_event_indicators
            } else {
                m.get_number_of_continuous_states
            }
        });
        let Some(f) = f else { return (STATUS_ERROR, 0) };
        let mut n = 0usize;
        // SAFETY: `n` is a valid place for one size_t; the instance is live.
        let raw = unsafe { f(self.handle, &mut n) };
        (raw, n)
    }

    /// `fmi3GetFMUState` into a new state; `None` if the FMU gave NULL.
    pub(crate) fn get_fmu_state(&mut self) -> (RawStatus, Option<FmuState>) {
        let mut ptr: FmuStatePtr = std::ptr::null_mut();
        // SAFETY: `ptr` is NULL, so the FMU allocates a new state and stores
        // its pointer there.
        let raw = unsafe { (self.f.get_fmu_state)(self.handle, &mut ptr) };
        (raw, FmuState::made(ptr, self.id))
    }

    /// `fmi3GetFMUState` into an existing state of this instance.
    pub(crate) fn update_fmu_state(&mut self, state: &mut FmuState, instance: &str) -> Result<RawStatus, ImportError> {
        own(self.id, state, "fmi3GetFMUState", instance)?;
        // SAFETY: `state.ptr` was made by this instance (owner checked) and
        // is not freed yet (freeing consumes the FmuState).
        Ok(unsafe { (self.f.get_fmu_state)(self.handle, &mut state.ptr) })
    }

    /// `fmi3SetFMUState`.
    pub(crate) fn set_fmu_state(&mut self, state: &FmuState, instance: &str) -> Result<RawStatus, ImportError> {
        own(self.id, state, "fmi3SetFMUState", instance)?;
        // SAFETY: a live state of this instance (see update_fmu_state).
        Ok(unsafe { (self.f.set_fmu_state)(self.handle, state.ptr) })
    }

    /// `fmi3FreeFMUState` (consumes the state).
    pub(crate) fn free_fmu_state(&mut self, state: FmuState, instance: &str) -> Result<RawStatus, ImportError> {
        own(self.id, &state, "fmi3FreeFMUState", instance)?;
        let mut ptr = state.ptr;
        // SAFETY: a live state of this instance, consumed here so it cannot
        // be used again.
        Ok(unsafe { (self.f.free_fmu_state)(self.handle, &mut ptr) })
    }

    /// `fmi3SerializedFMUStateSize` + `fmi3SerializeFMUState`: (name of the
    /// function whose status is returned, status, bytes).
    pub(crate) fn serialize_fmu_state(
        &mut self,
        state: &FmuState,
        instance: &str,
    ) -> Result<(&'static str, RawStatus, Vec<u8>), ImportError> {
        own(self.id, state, "fmi3SerializeFMUState", instance)?;
        let mut size: usize = 0;
        // SAFETY: a live state of this instance; `size` is a valid place.
        let raw = unsafe { (self.f.serialized_fmu_state_size)(self.handle, state.ptr, &mut size) };
        if !Status::gave_outputs(raw) {
            return Ok(("fmi3SerializedFMUStateSize", raw, Vec::new()));
        }
        let mut bytes = vec![0u8; size];
        // SAFETY: `bytes` has exactly `size` bytes, the size the FMU asked for.
        let raw = unsafe { (self.f.serialize_fmu_state)(self.handle, state.ptr, bytes.as_mut_ptr(), size) };
        Ok(("fmi3SerializeFMUState", raw, bytes))
    }

    /// `fmi3DeserializeFMUState` into a new state; `None` if the FMU gave NULL.
    pub(crate) fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> (RawStatus, Option<FmuState>) {
        let mut ptr: FmuStatePtr = std::ptr::null_mut();
        // SAFETY: `bytes` is valid for `bytes.len()` bytes; `ptr` is NULL so
        // the FMU allocates a new state.
        let raw = unsafe { (self.f.deserialize_fmu_state)(self.handle, bytes.as_ptr(), bytes.len(), &mut ptr) };
        (raw, FmuState::made(ptr, self.id))
    }
}

impl Drop for RawInstance {
    fn drop(&mut self) {
        // SAFETY: the instance is live and freed exactly once, here; the log
        // context and the library are fields dropped after this body, so
        // both outlive the FMU's last use of them. Also called after
        // fmi3Fatal so the FMU releases its memory.
        unsafe { (self.f.free_instance)(self.handle) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_logger_callback_names_the_instance() {
        let context = LogContext::named(None, 4, None, "ctrl", crate::import::FmiVersion::Fmi3);
        log_message(context.environment(), 1, c"logStatusWarning".as_ptr(), c"x is 2.5".as_ptr());
        let m = context.take();
        assert_eq!(m.len(), 1);
        assert_eq!((m[0].instance.as_str(), m[0].status, m[0].message.as_str()), ("ctrl", Status::Warning, "x is 2.5"));
        // A NULL environment or message is not a crash.
        log_message(std::ptr::null_mut(), 0, std::ptr::null(), std::ptr::null());
        log_message(context.environment(), 0, std::ptr::null(), std::ptr::null());
        assert_eq!(context.take()[0].message, "");
    }

    #[test]
    fn the_required_functions() {
        // The typed get/set of 13 types, 8 lifecycle functions, 6 FMU-state,
        // directional derivatives, configuration mode (2), event update.
        assert_eq!(FMI3_COMMON_FUNCTIONS.len(), 2 + 1 + 5 + 26 + 6 + 1 + 2 + 1);
        assert!(FMI3_CS_FUNCTIONS.contains(&"fmi3DoStep"));
        assert!(FMI3_ME_FUNCTIONS.contains(&"fmi3GetNumberOfContinuousStates"));
    }
}
