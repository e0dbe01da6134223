//! The FMI 2.0 binding: every FMI 2.0 function resolved once into structs
//! of raw function pointers, the callbacks (the variadic logger shim of
//! `csrc/logger.c`, memory) handed to `fmi2Instantiate`, and the FFI calls
//! on one instance (`RawInstance`), each made sound by its own checks
//! (buffer lengths, state ownership). Status interpretation is left to the
//! safe [`crate::import::Instance`].

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::Path;
use std::ptr::NonNull;
use std::sync::atomic::Ordering;
use std::sync::Arc;

use libloading::Library;

use crate::import::binding::{
    c_pointers, c_text, ffi_functions, missing_common, missing_of, own, same_length, wrong_version, Binding, FmuState,
    FmuStatePtr, LogContext, RawStatus, Status, ValueReference, NEXT_INSTANCE_ID, STATUS_ERROR,
};
use crate::import::{ImportError, Interface};

/// `fmi2Component`.
pub(crate) type Component = *mut c_void;
/// `fmi2Boolean`.
pub(crate) type Fmi2Boolean = c_int;

/// `fmi2True`.
pub(crate) const FMI2_TRUE: Fmi2Boolean = 1;
/// `fmi2False`.
pub(crate) const FMI2_FALSE: Fmi2Boolean = 0;
/// `fmi2CoSimulation` of the `fmi2Type` enum.
const FMI2_CO_SIMULATION: c_int = 1;
/// `fmi2ModelExchange` of the `fmi2Type` enum.
const FMI2_MODEL_EXCHANGE: c_int = 0;

fn boolean(b: bool) -> Fmi2Boolean {
    if b {
        FMI2_TRUE
    } else {
        FMI2_FALSE
    }
}

/// `fmi2Status f(fmi2Component, fmi2Real *, size_t)`: the vector getters of
/// Model Exchange.
type GetVectorFn = unsafe extern "C" fn(Component, *mut f64, usize) -> RawStatus;

/// `fmi2EventInfo`, filled by `fmi2NewDiscreteStates`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct EventInfo {
    pub(crate) new_discrete_states_needed: Fmi2Boolean,
    pub(crate) terminate_simulation: Fmi2Boolean,
    pub(crate) nominals_of_continuous_states_changed: Fmi2Boolean,
    pub(crate) values_of_continuous_states_changed: Fmi2Boolean,
    pub(crate) next_event_time_defined: Fmi2Boolean,
    pub(crate) next_event_time: f64,
}

/// `fmi2CallbackLogger`: printf-style, variadic.
pub(crate) type LoggerFn =
    unsafe extern "C" fn(*mut c_void, *const c_char, RawStatus, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub(crate) struct CallbackFunctions {
    pub(crate) logger: LoggerFn,
    pub(crate) allocate_memory: unsafe extern "C" fn(usize, usize) -> *mut c_void,
    pub(crate) free_memory: unsafe extern "C" fn(*mut c_void),
    pub(crate) step_finished: Option<unsafe extern "C" fn(*mut c_void, RawStatus)>,
    pub(crate) component_environment: *mut c_void,
}

// Defined in csrc/logger.c (compiled by build.rs).
extern "C" {
    fn cosim_fmi2_logger(
        env: *mut c_void,
        instance_name: *const c_char,
        status: RawStatus,
        category: *const c_char,
        message: *const c_char,
        ...
    );
    fn cosim_fmi2_allocate_memory(nobj: usize, size: usize) -> *mut c_void;
    fn cosim_fmi2_free_memory(obj: *mut c_void);
}

/// The callbacks to pass to `fmi2Instantiate`, with `context` as the
/// component environment (see [`LogContext::environment`]).
pub(crate) fn callbacks(context: &Arc<LogContext>) -> CallbackFunctions {
    CallbackFunctions {
        logger: cosim_fmi2_logger,
        allocate_memory: cosim_fmi2_allocate_memory,
        free_memory: cosim_fmi2_free_memory,
        step_finished: None,
        component_environment: context.environment(),
    }
}

ffi_functions! {
    /// The FMI 2.0 functions both interfaces share.
    CommonFunctions,
    /// Names of the FMI 2.0 functions common to Co-Simulation and Model
    /// Exchange, resolved at load (all required).
    FMI2_COMMON_FUNCTIONS,
{
    get_types_platform: "fmi2GetTypesPlatform" => unsafe extern "C" fn() -> *const c_char;
    get_version: "fmi2GetVersion" => unsafe extern "C" fn() -> *const c_char;
    set_debug_logging: "fmi2SetDebugLogging" =>
        unsafe extern "C" fn(Component, Fmi2Boolean, usize, *const *const c_char) -> RawStatus;
    instantiate: "fmi2Instantiate" => unsafe extern "C" fn(
        *const c_char, c_int, *const c_char, *const c_char,
        *const CallbackFunctions, Fmi2Boolean, Fmi2Boolean) -> Component;
    free_instance: "fmi2FreeInstance" => unsafe extern "C" fn(Component);
    setup_experiment: "fmi2SetupExperiment" =>
        unsafe extern "C" fn(Component, Fmi2Boolean, f64, f64, Fmi2Boolean, f64) -> RawStatus;
    enter_initialization_mode: "fmi2EnterInitializationMode" =>
        unsafe extern "C" fn(Component) -> RawStatus;
    exit_initialization_mode: "fmi2ExitInitializationMode" =>
        unsafe extern "C" fn(Component) -> RawStatus;
    terminate: "fmi2Terminate" => unsafe extern "C" fn(Component) -> RawStatus;
    reset: "fmi2Reset" => unsafe extern "C" fn(Component) -> RawStatus;
    get_real: "fmi2GetReal" =>
        unsafe extern "C" fn(Component, *const ValueReference, usize, *mut f64) -> RawStatus;
    get_integer: "fmi2GetInteger" =>
        unsafe extern "C" fn(Component, *const ValueReference, usize, *mut c_int) -> RawStatus;
    get_boolean: "fmi2GetBoolean" =>
        unsafe extern "C" fn(Component, *const ValueReference, usize, *mut Fmi2Boolean) -> RawStatus;
    get_string: "fmi2GetString" =>
        unsafe extern "C" fn(Component, *const ValueReference, usize, *mut *const c_char) -> RawStatus;
    set_real: "fmi2SetReal" =>
        unsafe extern "C" fn(Component, *const ValueReference, usize, *const f64) -> RawStatus;
    set_integer: "fmi2SetInteger" =>
        unsafe extern "C" fn(Component, *const ValueReference, usize, *const c_int) -> RawStatus;
    set_boolean: "fmi2SetBoolean" =>
        unsafe extern "C" fn(Component, *const ValueReference, usize, *const Fmi2Boolean) -> RawStatus;
    set_string: "fmi2SetString" =>
        unsafe extern "C" fn(Component, *const ValueReference, usize, *const *const c_char) -> RawStatus;
    get_fmu_state: "fmi2GetFMUstate" =>
        unsafe extern "C" fn(Component, *mut FmuStatePtr) -> RawStatus;
    set_fmu_state: "fmi2SetFMUstate" => unsafe extern "C" fn(Component, FmuStatePtr) -> RawStatus;
    free_fmu_state: "fmi2FreeFMUstate" =>
        unsafe extern "C" fn(Component, *mut FmuStatePtr) -> RawStatus;
    serialized_fmu_state_size: "fmi2SerializedFMUstateSize" =>
        unsafe extern "C" fn(Component, FmuStatePtr, *mut usize) -> RawStatus;
    serialize_fmu_state: "fmi2SerializeFMUstate" =>
        unsafe extern "C" fn(Component, FmuStatePtr, *mut c_char, usize) -> RawStatus;
    deserialize_fmu_state: "fmi2DeSerializeFMUstate" =>
        unsafe extern "C" fn(Component, *const c_char, usize, *mut FmuStatePtr) -> RawStatus;
    get_directional_derivative: "fmi2GetDirectionalDerivative" => unsafe extern "C" fn(
        Component, *const ValueReference, usize, *const ValueReference, usize,
        *const f64, *mut f64) -> RawStatus;
}
}

ffi_functions! {
    /// The functions only Co-Simulation has.
    CsFunctions,
    /// Names of the FMI 2.0 functions only Co-Simulation has.
    FMI2_CS_FUNCTIONS,
{
    set_real_input_derivatives: "fmi2SetRealInputDerivatives" => unsafe extern "C" fn(
        Component, *const ValueReference, usize, *const c_int, *const f64) -> RawStatus;
    get_real_output_derivatives: "fmi2GetRealOutputDerivatives" => unsafe extern "C" fn(
        Component, *const ValueReference, usize, *const c_int, *mut f64) -> RawStatus;
    do_step: "fmi2DoStep" => unsafe extern "C" fn(Component, f64, f64, Fmi2Boolean) -> RawStatus;
    cancel_step: "fmi2CancelStep" => unsafe extern "C" fn(Component) -> RawStatus;
    get_status: "fmi2GetStatus" => unsafe extern "C" fn(Component, c_int, *mut RawStatus) -> RawStatus;
    get_real_status: "fmi2GetRealStatus" =>
        unsafe extern "C" fn(Component, c_int, *mut f64) -> RawStatus;
    get_integer_status: "fmi2GetIntegerStatus" =>
        unsafe extern "C" fn(Component, c_int, *mut c_int) -> RawStatus;
    get_boolean_status: "fmi2GetBooleanStatus" =>
        unsafe extern "C" fn(Component, c_int, *mut Fmi2Boolean) -> RawStatus;
    get_string_status: "fmi2GetStringStatus" =>
        unsafe extern "C" fn(Component, c_int, *mut *const c_char) -> RawStatus;
}
}

ffi_functions! {
    /// The functions only Model Exchange has.
    MeFunctions,
    /// Names of the FMI 2.0 functions only Model Exchange has.
    FMI2_ME_FUNCTIONS,
{
    enter_event_mode: "fmi2EnterEventMode" => unsafe extern "C" fn(Component) -> RawStatus;
    new_discrete_states: "fmi2NewDiscreteStates" => unsafe extern "C" fn(Component, *mut EventInfo) -> RawStatus;
    enter_continuous_time_mode: "fmi2EnterContinuousTimeMode" => unsafe extern "C" fn(Component) -> RawStatus;
    completed_integrator_step: "fmi2CompletedIntegratorStep" =>
        unsafe extern "C" fn(Component, Fmi2Boolean, *mut Fmi2Boolean, *mut Fmi2Boolean) -> RawStatus;
    set_time: "fmi2SetTime" => unsafe extern "C" fn(Component, f64) -> RawStatus;
    set_continuous_states: "fmi2SetContinuousStates" => unsafe extern "C" fn(Component, *const f64, usize) -> RawStatus;
    get_derivatives: "fmi2GetDerivatives" => unsafe extern "C" fn(Component, *mut f64, usize) -> RawStatus;
    get_event_indicators: "fmi2GetEventIndicators" => unsafe extern "C" fn(Component, *mut f64, usize) -> RawStatus;
    get_continuous_states: "fmi2GetContinuousStates" => unsafe extern "C" fn(Component, *mut f64, usize) -> RawStatus;
    get_nominals_of_continuous_states: "fmi2GetNominalsOfContinuousStates" =>
        unsafe extern "C" fn(Component, *mut f64, usize) -> RawStatus;
}
}

/// The FMI 2.0 functions of one binary.
pub(crate) struct Api {
    pub(crate) common: CommonFunctions,
    pub(crate) cs: Result<CsFunctions, Vec<&'static str>>,
    pub(crate) me: Result<MeFunctions, Vec<&'static str>>,
}

impl Api {
    /// Resolves the functions of `library` (the binary at `path` of the FMU
    /// `fmu`) and checks `fmi2GetTypesPlatform` and `fmi2GetVersion`.
    pub(crate) fn resolve(fmu: &Path, path: &Path, library: &Library) -> Result<Api, ImportError> {
        // SAFETY: the file is the binary of an FMI 2.0 FMU (we are importing
        // it as one); FMI 2.0 fixes the C signature of every symbol resolved.
        let common =
            unsafe { CommonFunctions::resolve(library) }.map_err(|missing| missing_common(fmu, path, missing))?;
        // SAFETY: as above, for the functions of each interface.
        let cs = unsafe { CsFunctions::resolve(library) };
        // SAFETY: as above.
        let me = unsafe { MeFunctions::resolve(library) };

        // SAFETY: fmi2GetTypesPlatform takes no argument and returns a pointer
        // to a static NUL-terminated string (or NULL, checked in c_text).
        let types_platform = c_text(unsafe { (common.get_types_platform)() });
        if types_platform.as_deref() != Some("default") {
            return Err(ImportError::WrongTypesPlatform {
                fmu: fmu.to_path_buf(),
                library: path.to_path_buf(),
                found: types_platform.unwrap_or_else(|| "(NULL)".into()),
            });
        }
        // SAFETY: as above, for fmi2GetVersion.
        let version = c_text(unsafe { (common.get_version)() });
        if version.as_deref() != Some("2.0") {
            return Err(wrong_version(fmu, path, "fmi2GetVersion", "2.0", version));
        }
        Ok(Api { common, cs, me })
    }

    /// The functions of `interface` the binary lacks (empty if complete).
    pub(crate) fn missing(&self, interface: Interface) -> &[&'static str] {
        missing_of(interface, &self.cs, &self.me)
    }
}

/// What a Co-Simulation call gives on an instance without the CS functions
/// (the safe layer refuses such calls before; this keeps the raw layer
/// total).
extern "C" fn no_do_step(_: Component, _: f64, _: f64, _: Fmi2Boolean) -> RawStatus {
    STATUS_ERROR
}

/// The raw `fmi2GetReal`, `fmi2SetReal` and `fmi2DoStep` of one live FMI
/// 2.0 instance, with its `fmi2Component`: what a bare loop needs to
/// measure the cost of the checked [`crate::import::Instance`] calls
/// (`cosim/benches`). Getting it is safe; every call through it is `unsafe`
/// and checked by nobody.
///
/// # Safety (for the caller of the function pointers)
/// * pass `component` as the first argument, and only while the
///   [`crate::import::Instance`] it came from is alive (the borrow `'a`
///   keeps it alive and unused meanwhile; pointers copied out of this
///   struct must not outlive it either);
/// * `vr` must point to `n` value references and `value` to `n` `f64`s;
/// * keep the FMI call order (initialized, not terminated): the FMU checks
///   it and returns `fmi2Error`, which nobody turns into an error here;
/// * never from two threads at once (the instance is `Send`, not `Sync`).
pub struct RawCalls<'a> {
    /// The `fmi2Component`.
    pub component: *mut c_void,
    /// `fmi2GetReal(c, vr, n, value)`.
    pub get_real: unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut f64) -> c_int,
    /// `fmi2SetReal(c, vr, n, value)`.
    pub set_real: unsafe extern "C" fn(*mut c_void, *const u32, usize, *const f64) -> c_int,
    /// `fmi2DoStep(c, t, h, noSetFMUStatePriorToCurrentPoint)`.
    pub do_step: unsafe extern "C" fn(*mut c_void, f64, f64, c_int) -> c_int,
    pub(crate) _instance: std::marker::PhantomData<&'a mut ()>,
}

/// An instantiated FMI 2.0 component with the FFI calls on it. It owns what
/// the FMU may use while the component lives: the callbacks, the log
/// context, and the library (`Arc<Binding>`); `Drop` frees the component
/// before them.
pub(crate) struct RawInstance {
    component: Component,
    pub(crate) id: u64,
    f: CommonFunctions,
    cs: Option<CsFunctions>,
    me: Option<MeFunctions>,
    string_scratch: Vec<*const c_char>,
    // From `Box::into_raw`, reclaimed in `Drop` after the component is freed
    // (a raw pointer, so moving the RawInstance asserts nothing over the
    // memory the FMU reads).
    callbacks: NonNull<CallbackFunctions>,
    // Field order = drop order, after `Drop::drop` freed the component.
    context: Arc<LogContext>,
    _binding: Arc<Binding>,
}

// SAFETY: an FMI 2.0 component may be called from any thread as long as calls
// are not concurrent; every FFI method takes `&mut self`, so they never are.
// The log context is synchronised (Mutex) and its sink is `Send + Sync`.
unsafe impl Send for RawInstance {}

impl RawInstance {
    /// `fmi2Instantiate` for `interface` (the caller checked that the
    /// binding offers it, and that it is an FMI 2.0 binding). On failure
    /// (NULL, or a binding of another version) gives the context back, with
    /// whatever the FMU logged.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn instantiate(
        binding: Arc<Binding>,
        interface: Interface,
        name: &CStr,
        guid: &CStr,
        resource_location: &CStr,
        visible: bool,
        logging_on: bool,
        context: Arc<LogContext>,
    ) -> Result<RawInstance, Arc<LogContext>> {
        let crate::import::binding::Api::Fmi2(api) = &binding.api else { return Err(context) };
        let (f, cs, me) = (api.common, api.cs.as_ref().ok().copied(), api.me.as_ref().ok().copied());
        let callbacks = NonNull::from(Box::leak(Box::new(callbacks(&context))));
        // SAFETY: the strings are NUL-terminated and live across the call;
        // `callbacks` and the context it points to are heap allocations
        // (stable addresses) owned by the RawInstance, which frees the
        // component before releasing them, so they outlive every use by the
        // FMU; the function pointer's library is kept alive by `binding`.
        let component = unsafe {
            (f.instantiate)(
                name.as_ptr(),
                match interface {
                    Interface::CoSimulation => FMI2_CO_SIMULATION,
                    Interface::ModelExchange => FMI2_MODEL_EXCHANGE,
                },
                guid.as_ptr(),
                resource_location.as_ptr(),
                callbacks.as_ptr(),
                boolean(visible),
                boolean(logging_on),
            )
        };
        if component.is_null() {
            // SAFETY: from Box::leak above; the failed instantiation left no
            // component that could still use it.
            drop(unsafe { Box::from_raw(callbacks.as_ptr()) });
            return Err(context);
        }
        Ok(RawInstance {
            component,
            id: NEXT_INSTANCE_ID.fetch_add(1, Ordering::Relaxed),
            f,
            cs,
            me,
            string_scratch: Vec::new(),
            callbacks,
            context,
            _binding: binding,
        })
    }

    /// The component handle and the real-valued stepping functions, for a
    /// baseline that calls them without the safe wrapper (see [`RawCalls`]).
    pub(crate) fn raw_calls(&mut self) -> RawCalls<'_> {
        RawCalls {
            component: self.component,
            get_real: self.f.get_real,
            set_real: self.f.set_real,
            do_step: self.cs.map_or(no_do_step, |c| c.do_step),
            _instance: std::marker::PhantomData,
        }
    }

    /// The log context (messages of this instance).
    pub(crate) fn context(&self) -> &LogContext {
        &self.context
    }

    /// `fmi2SetDebugLogging`.
    pub(crate) fn set_debug_logging(&mut self, on: bool, categories: &[CString]) -> RawStatus {
        let pointers = c_pointers(categories);
        // SAFETY: `pointers` holds `len` NUL-terminated strings owned by
        // `categories`, alive across the call; the component is live (freed
        // only in Drop).
        unsafe { (self.f.set_debug_logging)(self.component, boolean(on), pointers.len(), pointers.as_ptr()) }
    }

    /// `fmi2SetupExperiment`.
    pub(crate) fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> RawStatus {
        // SAFETY: plain values; the component is live.
        unsafe {
            (self.f.setup_experiment)(
                self.component,
                boolean(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start_time,
                boolean(stop_time.is_some()),
                stop_time.unwrap_or(0.0),
            )
        }
    }

    fn simple(&mut self, f: unsafe extern "C" fn(Component) -> RawStatus) -> RawStatus {
        // SAFETY: `f` is one of this library's `fmi2Status f(fmi2Component)`
        // functions (see the callers); the component is live.
        unsafe { f(self.component) }
    }

    /// `fmi2EnterInitializationMode`.
    pub(crate) fn enter_initialization_mode(&mut self) -> RawStatus {
        self.simple(self.f.enter_initialization_mode)
    }

    /// `fmi2ExitInitializationMode`.
    pub(crate) fn exit_initialization_mode(&mut self) -> RawStatus {
        self.simple(self.f.exit_initialization_mode)
    }

    /// `fmi2Terminate`.
    pub(crate) fn terminate(&mut self) -> RawStatus {
        self.simple(self.f.terminate)
    }

    /// `fmi2Reset`.
    pub(crate) fn reset(&mut self) -> RawStatus {
        self.simple(self.f.reset)
    }

    /// `fmi2CancelStep`.
    pub(crate) fn cancel_step(&mut self) -> RawStatus {
        match self.cs.map(|c| c.cancel_step) {
            Some(f) => self.simple(f),
            None => STATUS_ERROR,
        }
    }

    /// `fmi2GetReal`.
    pub(crate) fn get_float64(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<RawStatus, ImportError> {
        same_length("fmi2GetReal", vrs.len(), values.len())?;
        // SAFETY: both buffers hold `vrs.len()` elements (checked); the FMU
        // writes at most that many values.
        Ok(unsafe { (self.f.get_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) })
    }

    /// `fmi2SetReal`.
    pub(crate) fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> Result<RawStatus, ImportError> {
        same_length("fmi2SetReal", vrs.len(), values.len())?;
        // SAFETY: both buffers hold `vrs.len()` elements (checked).
        Ok(unsafe { (self.f.set_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) })
    }

    /// `fmi2GetInteger`.
    pub(crate) fn get_int32(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<RawStatus, ImportError> {
        same_length("fmi2GetInteger", vrs.len(), values.len())?;
        // SAFETY: both buffers hold `vrs.len()` elements (checked); i32 is
        // fmi2Integer (C int).
        Ok(unsafe { (self.f.get_integer)(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) })
    }

    /// `fmi2SetInteger`.
    pub(crate) fn set_int32(&mut self, vrs: &[u32], values: &[i32]) -> Result<RawStatus, ImportError> {
        same_length("fmi2SetInteger", vrs.len(), values.len())?;
        // SAFETY: both buffers hold `vrs.len()` elements (checked).
        Ok(unsafe { (self.f.set_integer)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) })
    }

    /// `fmi2GetBoolean` (fmi2Boolean values).
    pub(crate) fn get_boolean(&mut self, vrs: &[u32], values: &mut [Fmi2Boolean]) -> Result<RawStatus, ImportError> {
        same_length("fmi2GetBoolean", vrs.len(), values.len())?;
        // SAFETY: both buffers hold `vrs.len()` elements (checked).
        Ok(unsafe { (self.f.get_boolean)(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) })
    }

    /// `fmi2SetBoolean` (fmi2Boolean values).
    pub(crate) fn set_boolean(&mut self, vrs: &[u32], values: &[Fmi2Boolean]) -> Result<RawStatus, ImportError> {
        same_length("fmi2SetBoolean", vrs.len(), values.len())?;
        // SAFETY: both buffers hold `vrs.len()` elements (checked).
        Ok(unsafe { (self.f.set_boolean)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) })
    }

    /// `fmi2GetString`, copied into `values` (their buffers are reused).
    /// Also returns the index of the first NULL string the FMU gave (read as
    /// empty).
    pub(crate) fn get_string(
        &mut self,
        vrs: &[u32],
        values: &mut [String],
    ) -> Result<(RawStatus, Option<usize>), ImportError> {
        same_length("fmi2GetString", vrs.len(), values.len())?;
        self.string_scratch.clear();
        self.string_scratch.resize(vrs.len(), std::ptr::null());
        // SAFETY: the pointer buffer and `vrs` hold `vrs.len()` elements.
        let raw =
            unsafe { (self.f.get_string)(self.component, vrs.as_ptr(), vrs.len(), self.string_scratch.as_mut_ptr()) };
        let mut null_at = None;
        if Status::gave_outputs(raw) {
            for (i, (out, &p)) in values.iter_mut().zip(&self.string_scratch).enumerate() {
                out.clear();
                if p.is_null() {
                    null_at.get_or_insert(i);
                    continue;
                }
                // SAFETY: non-NULL; FMI 2.0 keeps the strings valid until the
                // next call into the FMU, and we copy them before that.
                out.push_str(&unsafe { CStr::from_ptr(p) }.to_string_lossy());
            }
        }
        Ok((raw, null_at))
    }

    /// `fmi2SetString`.
    pub(crate) fn set_string(&mut self, vrs: &[u32], values: &[CString]) -> Result<RawStatus, ImportError> {
        same_length("fmi2SetString", vrs.len(), values.len())?;
        let pointers = c_pointers(values);
        // SAFETY: `pointers` holds `vrs.len()` NUL-terminated strings owned
        // by `values`, alive across the call (the FMU must copy them).
        Ok(unsafe { (self.f.set_string)(self.component, vrs.as_ptr(), vrs.len(), pointers.as_ptr()) })
    }

    /// `fmi2DoStep`.
    pub(crate) fn do_step(&mut self, t: f64, h: f64, no_set_prior: bool) -> RawStatus {
        let Some(f) = self.cs.map(|c| c.do_step) else { return STATUS_ERROR };
        // SAFETY: plain values; the component is live.
        unsafe { f(self.component, t, h, boolean(no_set_prior)) }
    }

    /// `fmi2SetRealInputDerivatives`.
    pub(crate) fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<RawStatus, ImportError> {
        same_length("fmi2SetRealInputDerivatives", vrs.len(), orders.len())?;
        same_length("fmi2SetRealInputDerivatives", vrs.len(), values.len())?;
        let Some(f) = self.cs.map(|c| c.set_real_input_derivatives) else { return Ok(STATUS_ERROR) };
        // SAFETY: the three buffers hold `vrs.len()` elements (checked).
        Ok(unsafe { f(self.component, vrs.as_ptr(), vrs.len(), orders.as_ptr(), values.as_ptr()) })
    }

    /// `fmi2GetRealOutputDerivatives`.
    pub(crate) fn get_real_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &mut [f64],
    ) -> Result<RawStatus, ImportError> {
        same_length("fmi2GetRealOutputDerivatives", vrs.len(), orders.len())?;
        same_length("fmi2GetRealOutputDerivatives", vrs.len(), values.len())?;
        let Some(f) = self.cs.map(|c| c.get_real_output_derivatives) else { return Ok(STATUS_ERROR) };
        // SAFETY: the three buffers hold `vrs.len()` elements (checked).
        Ok(unsafe { f(self.component, vrs.as_ptr(), vrs.len(), orders.as_ptr(), values.as_mut_ptr()) })
    }

    /// `fmi2GetDirectionalDerivative`.
    pub(crate) fn get_directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<RawStatus, ImportError> {
        same_length("fmi2GetDirectionalDerivative", knowns.len(), dv_known.len())?;
        same_length("fmi2GetDirectionalDerivative", unknowns.len(), dv_unknown.len())?;
        // SAFETY: each pointer/length pair matches its buffer (checked).
        Ok(unsafe {
            (self.f.get_directional_derivative)(
                self.component,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                dv_known.as_ptr(),
                dv_unknown.as_mut_ptr(),
            )
        })
    }

    /// `fmi2GetStatus`: (call status, value).
    pub(crate) fn get_status(&mut self, kind: c_int) -> (RawStatus, RawStatus) {
        let mut value: RawStatus = 0;
        let Some(f) = self.cs.map(|c| c.get_status) else { return (STATUS_ERROR, value) };
        // SAFETY: `value` is a valid place for one fmi2Status.
        let raw = unsafe { f(self.component, kind, &mut value) };
        (raw, value)
    }

    /// `fmi2GetRealStatus`.
    pub(crate) fn get_real_status(&mut self, kind: c_int) -> (RawStatus, f64) {
        let mut value = 0.0;
        let Some(f) = self.cs.map(|c| c.get_real_status) else { return (STATUS_ERROR, value) };
        // SAFETY: `value` is a valid place for one fmi2Real.
        let raw = unsafe { f(self.component, kind, &mut value) };
        (raw, value)
    }

    /// `fmi2GetIntegerStatus`.
    pub(crate) fn get_integer_status(&mut self, kind: c_int) -> (RawStatus, i32) {
        let mut value: c_int = 0;
        let Some(f) = self.cs.map(|c| c.get_integer_status) else { return (STATUS_ERROR, value) };
        // SAFETY: `value` is a valid place for one fmi2Integer.
        let raw = unsafe { f(self.component, kind, &mut value) };
        (raw, value)
    }

    /// `fmi2GetBooleanStatus`.
    pub(crate) fn get_boolean_status(&mut self, kind: c_int) -> (RawStatus, bool) {
        let mut value: Fmi2Boolean = FMI2_FALSE;
        let Some(f) = self.cs.map(|c| c.get_boolean_status) else { return (STATUS_ERROR, false) };
        // SAFETY: `value` is a valid place for one fmi2Boolean.
        let raw = unsafe { f(self.component, kind, &mut value) };
        (raw, value != FMI2_FALSE)
    }

    /// `fmi2GetStringStatus` (copied; NULL reads as empty).
    pub(crate) fn get_string_status(&mut self, kind: c_int) -> (RawStatus, String) {
        let mut value: *const c_char = std::ptr::null();
        let Some(f) = self.cs.map(|c| c.get_string_status) else { return (STATUS_ERROR, String::new()) };
        // SAFETY: `value` is a valid place for one fmi2String.
        let raw = unsafe { f(self.component, kind, &mut value) };
        // c_text copies the string now, before any other call into the FMU.
        (raw, c_text(value).unwrap_or_default())
    }

    // ------------------------------------------------ Model Exchange calls
    // Each returns fmi2Error when the binding lacks the ME functions (the
    // safe layer only makes ME instances of bindings that offer them).

    /// `fmi2EnterEventMode`.
    pub(crate) fn enter_event_mode(&mut self) -> RawStatus {
        match self.me.map(|m| m.enter_event_mode) {
            Some(f) => self.simple(f),
            None => STATUS_ERROR,
        }
    }

    /// `fmi2EnterContinuousTimeMode`.
    pub(crate) fn enter_continuous_time_mode(&mut self) -> RawStatus {
        match self.me.map(|m| m.enter_continuous_time_mode) {
            Some(f) => self.simple(f),
            None => STATUS_ERROR,
        }
    }

    /// `fmi2NewDiscreteStates`.
    pub(crate) fn new_discrete_states(&mut self, info: &mut EventInfo) -> RawStatus {
        let Some(f) = self.me.map(|m| m.new_discrete_states) else { return STATUS_ERROR };
        // SAFETY: `info` is a valid, exclusive place for one fmi2EventInfo
        // (#[repr(C)], same layout); the component is live.
        unsafe { f(self.component, info) }
    }

    /// `fmi2CompletedIntegratorStep`: (status, enterEventMode, terminateSimulation).
    pub(crate) fn completed_integrator_step(&mut self, no_set_prior: bool) -> (RawStatus, bool, bool) {
        let Some(f) = self.me.map(|m| m.completed_integrator_step) else { return (STATUS_ERROR, false, false) };
        let (mut enter, mut terminate) = (FMI2_FALSE, FMI2_FALSE);
        // SAFETY: both out-pointers are valid places for one fmi2Boolean;
        // the component is live.
        let raw = unsafe { f(self.component, boolean(no_set_prior), &mut enter, &mut terminate) };
        (raw, enter != FMI2_FALSE, terminate != FMI2_FALSE)
    }

    /// `fmi2SetTime`.
    pub(crate) fn set_time(&mut self, time: f64) -> RawStatus {
        let Some(f) = self.me.map(|m| m.set_time) else { return STATUS_ERROR };
        // SAFETY: a plain value; the component is live.
        unsafe { f(self.component, time) }
    }

    /// `fmi2SetContinuousStates` (n = `x.len()`).
    pub(crate) fn set_continuous_states(&mut self, x: &[f64]) -> RawStatus {
        let Some(f) = self.me.map(|m| m.set_continuous_states) else { return STATUS_ERROR };
        // SAFETY: `x` holds exactly `x.len()` values, the count passed.
        unsafe { f(self.component, x.as_ptr(), x.len()) }
    }

    /// One of the `fmi2Get...(c, double *, size_t n)` ME functions into `out`
    /// (n = `out.len()`).
    fn get_vector(&mut self, pick: fn(&MeFunctions) -> GetVectorFn, out: &mut [f64]) -> RawStatus {
        let Some(f) = self.me.as_ref().map(pick) else { return STATUS_ERROR };
        // SAFETY: `out` has room for exactly `out.len()` values, the count
        // passed; `f` is one of this library's getters of that signature.
        unsafe { f(self.component, out.as_mut_ptr(), out.len()) }
    }

    /// `fmi2GetDerivatives`.
    pub(crate) fn get_derivatives(&mut self, out: &mut [f64]) -> RawStatus {
        self.get_vector(|m| m.get_derivatives, out)
    }

    /// `fmi2GetEventIndicators`.
    pub(crate) fn get_event_indicators(&mut self, out: &mut [f64]) -> RawStatus {
        self.get_vector(|m| m.get_event_indicators, out)
    }

    /// `fmi2GetContinuousStates`.
    pub(crate) fn get_continuous_states(&mut self, out: &mut [f64]) -> RawStatus {
        self.get_vector(|m| m.get_continuous_states, out)
    }

    /// `fmi2GetNominalsOfContinuousStates`.
    pub(crate) fn get_nominals_of_continuous_states(&mut self, out: &mut [f64]) -> RawStatus {
        self.get_vector(|m| m.get_nominals_of_continuous_states, out)
    }

    /// `fmi2GetFMUstate` into a new state; `None` if the FMU gave NULL.
    pub(crate) fn get_fmu_state(&mut self) -> (RawStatus, Option<FmuState>) {
        let mut ptr: FmuStatePtr = std::ptr::null_mut();
        // SAFETY: `ptr` is NULL, so the FMU allocates a new state and stores
        // its pointer there.
        let raw = unsafe { (self.f.get_fmu_state)(self.component, &mut ptr) };
        (raw, FmuState::made(ptr, self.id))
    }

    /// `fmi2GetFMUstate` into an existing state of this instance.
    pub(crate) fn update_fmu_state(&mut self, state: &mut FmuState, instance: &str) -> Result<RawStatus, ImportError> {
        own(self.id, state, "fmi2GetFMUstate", instance)?;
        // SAFETY: `state.ptr` was made by this component (owner checked) and
        // is not freed yet (freeing consumes the FmuState).
        Ok(unsafe { (self.f.get_fmu_state)(self.component, &mut state.ptr) })
    }

    /// `fmi2SetFMUstate`.
    pub(crate) fn set_fmu_state(&mut self, state: &FmuState, instance: &str) -> Result<RawStatus, ImportError> {
        own(self.id, state, "fmi2SetFMUstate", instance)?;
        // SAFETY: a live state of this component (see update_fmu_state).
        Ok(unsafe { (self.f.set_fmu_state)(self.component, state.ptr) })
    }

    /// `fmi2FreeFMUstate` (consumes the state).
    pub(crate) fn free_fmu_state(&mut self, state: FmuState, instance: &str) -> Result<RawStatus, ImportError> {
        own(self.id, &state, "fmi2FreeFMUstate", instance)?;
        let mut ptr = state.ptr;
        // SAFETY: a live state of this component, consumed here so it cannot
        // be used again.
        Ok(unsafe { (self.f.free_fmu_state)(self.component, &mut ptr) })
    }

    /// `fmi2SerializedFMUstateSize` + `fmi2SerializeFMUstate`: (name of the
    /// function whose status is returned, status, bytes).
    pub(crate) fn serialize_fmu_state(
        &mut self,
        state: &FmuState,
        instance: &str,
    ) -> Result<(&'static str, RawStatus, Vec<u8>), ImportError> {
        own(self.id, state, "fmi2SerializeFMUstate", instance)?;
        let mut size: usize = 0;
        // SAFETY: a live state of this component; `size` is a valid place.
        let raw = unsafe { (self.f.serialized_fmu_state_size)(self.component, state.ptr, &mut size) };
        if !Status::gave_outputs(raw) {
            return Ok(("fmi2SerializedFMUstateSize", raw, Vec::new()));
        }
        let mut bytes = vec![0u8; size];
        // SAFETY: `bytes` has exactly `size` bytes, the size the FMU asked for.
        let raw = unsafe { (self.f.serialize_fmu_state)(self.component, state.ptr, bytes.as_mut_ptr().cast(), size) };
        Ok(("fmi2SerializeFMUstate", raw, bytes))
    }

    /// `fmi2DeSerializeFMUstate` into a new state; `None` if the FMU gave NULL.
    pub(crate) fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> (RawStatus, Option<FmuState>) {
        let mut ptr: FmuStatePtr = std::ptr::null_mut();
        // SAFETY: `bytes` is valid for `bytes.len()` bytes; `ptr` is NULL so
        // the FMU allocates a new state.
        let raw =
            unsafe { (self.f.deserialize_fmu_state)(self.component, bytes.as_ptr().cast(), bytes.len(), &mut ptr) };
        (raw, FmuState::made(ptr, self.id))
    }
}

impl Drop for RawInstance {
    fn drop(&mut self) {
        // SAFETY: the component is live and freed exactly once, here; the
        // callbacks are released just below and the log context and library
        // are fields dropped after this body, so all outlive the FMU's last
        // use of them. Also called after fmi2Fatal (the only call made then)
        // so the FMU releases its memory.
        unsafe { (self.f.free_instance)(self.component) };
        // SAFETY: from Box::leak in `instantiate`, released once, after the
        // component that used it is gone.
        drop(unsafe { Box::from_raw(self.callbacks.as_ptr()) });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::import::binding::LogMessage;

    /// Check that the C logger formats printf arguments.
    fn format_through_logger(format: &CStr, value: f64, text: &CStr) -> Vec<LogMessage> {
        let context = LogContext::named(None, 8, None, "", crate::import::FmiVersion::Fmi2);
        let callbacks = callbacks(&context);
        // SAFETY: calls the shim exactly as an FMU would, with the environment
        // from `callbacks`, a format string and arguments that match it (the
        // caller passes a format with exactly one %g/%f and one %s).
        unsafe {
            (callbacks.logger)(
                callbacks.component_environment,
                c"test".as_ptr(),
                1,
                c"logStatusWarning".as_ptr(),
                format.as_ptr(),
                value,
                text.as_ptr(),
            );
        }
        context.take()
    }

    #[test]
    fn logger_formats_printf_arguments() {
        let messages = format_through_logger(c"x = %g, name = %s", 2.5, c"abc");
        assert_eq!(messages.len(), 1);
        assert_eq!(messages[0].message, "x = 2.5, name = abc");
        assert_eq!(messages[0].status, Status::Warning);
        assert_eq!(messages[0].instance, "test");
        assert_eq!(messages[0].category, "logStatusWarning");
    }

    #[test]
    fn logger_grows_buffer_for_long_messages() {
        let long = std::ffi::CString::new("y".repeat(5000)).unwrap();
        let messages = format_through_logger(c"%.1f %s", 1.0, &long);
        assert_eq!(messages[0].message.len(), 4 + 5000);
    }

    #[test]
    fn every_function_is_listed() {
        // FMI 2.0 section 2.1 (common), 4.2 (CS), 3.2 (ME)
        assert_eq!(FMI2_COMMON_FUNCTIONS.len() + FMI2_CS_FUNCTIONS.len(), 34);
        assert_eq!(FMI2_ME_FUNCTIONS.len(), 10);
    }
}
