//! The extern "C" functions of fmi3Functions.h: every FMI 3.0 function, for a co-simulation
//! FMU of any [`Model`](crate::runtime::Model) (docs/model.md §6): `export_fmi3!(path::to::Model)`
//! defines them.
//!
//! Mechanical glue only: check array sizes, turn C arrays into slices, map the FMI 3.0 value
//! references to the model's variables (`Model::fmi3_variable`), and hand over to the runtime
//! (its `c_glue` catches every panic, so none crosses the C boundary). The functions of
//! interface types and capabilities this FMU does not provide (Model Exchange, Scheduled
//! Execution, event mode, clocks, configuration mode, adjoint derivatives, per-element
//! dependencies) exist and refuse with fmi3Error and a log line saying why.

/// Defines every function of fmi3Functions.h for the model `$model` (a type implementing
/// `runtime::Model`), `#[no_mangle]`, in a module `fmi3_functions` re-exported where the
/// macro is called. One model per FMU binary: a crate exports one model with one version.
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        /// The model this FMU exports through FMI 3.0.
        type Fmi3Model = $model;

        /// The extern "C" functions of fmi3Functions.h over `Fmi3Model`. SAFETY (every
        /// unsafe block): the master's arguments of the call, checked for NULL by the glue.
        #[allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
        pub mod fmi3_functions {
            use $crate::fmi3::instance::*;
            use $crate::fmi3::types::*;
            use $crate::runtime::c_args::{c_str, free_state, slice, slice_mut};
            use $crate::runtime::{c_glue, Error, Fmi3Variable, Model, Outcome};
            use std::os::raw::c_char;
            use std::path::PathBuf;

            type M = super::Fmi3Model;

            // -------------------------------------------------------- version, logging

            // A byte string, not a c"" literal: those need Rust 1.77, the library builds with 1.63.
            #[allow(clippy::manual_c_str_literals)]
            #[no_mangle]
            pub extern "C" fn fmi3GetVersion() -> *const c_char {
                b"3.0\0".as_ptr() as *const c_char
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: Fmi3Instance,
                logging_on: Fmi3Boolean,
                n_categories: usize,
                categories: *const Fmi3String,
            ) -> Fmi3Status {
                let details = || format!("loggingOn={logging_on}, nCategories={n_categories}");
                unsafe {
                    run::<M, _>(c, "fmi3SetDebugLogging", ANY, details, |inst| {
                        c_glue::set_debug_logging(inst, logging_on != FMI3_FALSE, categories, n_categories)
                    })
                }
            }

            // -------------------------------------------------------- instantiation

            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                instance_name: Fmi3String,
                _instantiation_token: Fmi3String,
                _resource_path: Fmi3String,
                _visible: Fmi3Boolean,
                _logging_on: Fmi3Boolean,
                environment: Fmi3InstanceEnvironment,
                log_message: Fmi3LogMessageCallback,
            ) -> Fmi3Instance {
                let function = "fmi3InstantiateModelExchange";
                unsafe { refuse_instantiation(instance_name, environment, log_message, function, NOT_MODEL_EXCHANGE) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                instance_name: Fmi3String,
                _instantiation_token: Fmi3String,
                _resource_path: Fmi3String,
                _visible: Fmi3Boolean,
                _logging_on: Fmi3Boolean,
                environment: Fmi3InstanceEnvironment,
                log_message: Fmi3LogMessageCallback,
                _clock_update: Fmi3ClockUpdateCallback,
                _lock_preemption: Fmi3LockPreemptionCallback,
                _unlock_preemption: Fmi3UnlockPreemptionCallback,
            ) -> Fmi3Instance {
                let (function, reason) = ("fmi3InstantiateScheduledExecution", NOT_SCHEDULED_EXECUTION);
                unsafe { refuse_instantiation(instance_name, environment, log_message, function, reason) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                instance_name: Fmi3String,
                instantiation_token: Fmi3String,
                resource_path: Fmi3String,
                _visible: Fmi3Boolean,
                logging_on: Fmi3Boolean,
                event_mode_used: Fmi3Boolean,
                _early_return_allowed: Fmi3Boolean,
                _required_intermediate_variables: *const Fmi3ValueReference,
                n_required_intermediate_variables: usize,
                environment: Fmi3InstanceEnvironment,
                log_message: Fmi3LogMessageCallback,
                _intermediate_update: Fmi3IntermediateUpdateCallback,
            ) -> Fmi3Instance {
                // Without a logger there is nobody to tell why: refuse silently.
                let callback = match log_message {
                    Some(callback) => callback,
                    None => return std::ptr::null_mut(),
                };
                let checks = || {
                    let expected = <M as Model>::FMI3_INSTANTIATION_TOKEN;
                    match unsafe { c_str(instantiation_token) } {
                        Some(t) if t == expected => {}
                        Some(t) => return Err(format!("instantiationToken {t} does not match this FMU's {expected}")),
                        None => return Err("instantiationToken is NULL".into()),
                    }
                    if event_mode_used != FMI3_FALSE {
                        return Err(format!("eventModeUsed = true refused: {NO_EVENT_MODE}"));
                    }
                    if n_required_intermediate_variables != 0 {
                        return Err(format!("requiredIntermediateVariables refused: {NO_INTERMEDIATE_UPDATE}"));
                    }
                    match unsafe { c_str(resource_path) } {
                        Some(r) if !r.is_empty() => Ok((PathBuf::from(r), format!("resourcePath={r}"))),
                        _ => Err("resourcePath is NULL or empty: the FMU needs its resources/presets".into()),
                    }
                };
                c_glue::instantiate::<M, _>(
                    "fmi3InstantiateCoSimulation",
                    unsafe { c_str(instance_name) },
                    logging_on != FMI3_FALSE,
                    state_name,
                    |_| CallbackSink { callback, environment },
                    checks,
                )
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeInstance(c: Fmi3Instance) {
                unsafe { c_glue::free::<M>(c, "fmi3FreeInstance") }
            }

            // -------------------------------------------------------- life cycle

            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                c: Fmi3Instance,
                _tolerance_defined: Fmi3Boolean,
                _tolerance: Fmi3Float64,
                start_time: Fmi3Float64,
                stop_time_defined: Fmi3Boolean,
                stop_time: Fmi3Float64,
            ) -> Fmi3Status {
                let details =
                    || format!("startTime={start_time}, stopTimeDefined={stop_time_defined}, stopTime={stop_time}");
                unsafe {
                    run::<M, _>(c, "fmi3EnterInitializationMode", INSTANTIATED, details, |inst| {
                        let stop = if stop_time_defined != FMI3_FALSE { Some(stop_time) } else { None };
                        inst.setup_experiment(start_time, stop)?;
                        inst.enter_initialization_mode()
                    })
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: Fmi3Instance) -> Fmi3Status {
                unsafe {
                    run::<M, _>(c, "fmi3ExitInitializationMode", INITIALIZATION, String::new, |inst| {
                        inst.exit_initialization_mode()
                    })
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3Terminate(c: Fmi3Instance) -> Fmi3Status {
                unsafe { run::<M, _>(c, "fmi3Terminate", STEP, String::new, |inst| inst.terminate()) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3Reset(c: Fmi3Instance) -> Fmi3Status {
                unsafe { run::<M, _>(c, "fmi3Reset", ANY, String::new, |inst| inst.reset()) }
            }

            // -------------------------------------------------------- get / set

            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFloat64(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                values: *mut Fmi3Float64,
                n_values: usize,
            ) -> Fmi3Status {
                unsafe {
                    get::<M, _, _>(c, "fmi3GetFloat64", (vr, nvr), (values, n_values), |inst, r, slot| {
                        let slot = std::slice::from_mut(slot);
                        match M::fmi3_variable(r) {
                            Some(Fmi3Variable::Float64(var)) => inst.get_reals(&[var.vr], slot),
                            Some(Fmi3Variable::InputDerivative(var)) => {
                                inst.get_input_derivatives(&[var.vr], slot).map(Outcome::from)
                            }
                            Some(Fmi3Variable::Time) => {
                                slot[0] = inst.time();
                                Ok(Outcome::Ok)
                            }
                            _ => Err(unknown_vr("Float64", r)),
                        }
                    })
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFloat64(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                values: *const Fmi3Float64,
                n_values: usize,
            ) -> Fmi3Status {
                unsafe {
                    set::<M, _>(c, "fmi3SetFloat64", (vr, nvr), (values, n_values), |inst, r, v| {
                        match M::fmi3_variable(r) {
                            // der(u) is a variable of its own in FMI 3.0: setting u keeps it.
                            Some(Fmi3Variable::Float64(var)) => inst.set_reals(&[var.vr], &[v]),
                            Some(Fmi3Variable::InputDerivative(var)) => inst
                                .set_input_derivatives(&[var.vr], &[1], &[v])
                                .map_err(|e| e.context(&format!("der({})", var.name))),
                            Some(Fmi3Variable::Time) => {
                                Err(refused("`time` is the independent variable: fmi3DoStep advances it"))
                            }
                            _ => Err(unknown_vr("Float64", r)),
                        }
                    })
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt64(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                values: *mut Fmi3Int64,
                n_values: usize,
            ) -> Fmi3Status {
                unsafe {
                    get::<M, _, _>(c, "fmi3GetInt64", (vr, nvr), (values, n_values), |inst, r, slot| {
                        match M::fmi3_variable(r) {
                            Some(Fmi3Variable::Enumeration(var)) => {
                                let mut code = [0];
                                let result = inst.get_integers(&[var.vr], &mut code);
                                *slot = i64::from(code[0]);
                                result
                            }
                            _ => Err(unknown_vr("Int64 (Enumeration)", r)),
                        }
                    })
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt64(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                values: *const Fmi3Int64,
                n_values: usize,
            ) -> Fmi3Status {
                unsafe {
                    set::<M, _>(c, "fmi3SetInt64", (vr, nvr), (values, n_values), |inst, r, v| {
                        match M::fmi3_variable(r) {
                            // Out of i32 range is out of every enumeration's range: the model's
                            // check names the items.
                            Some(Fmi3Variable::Enumeration(var)) => {
                                inst.set_integers(&[var.vr], &[i32::try_from(v).unwrap_or(i32::MIN)])
                            }
                            _ => Err(unknown_vr("Int64 (Enumeration)", r)),
                        }
                    })
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetString(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                values: *mut Fmi3String,
                n_values: usize,
            ) -> Fmi3Status {
                unsafe {
                    run::<M, _>(c, "fmi3GetString", READABLE, || vr_list(vr, nvr), |inst| {
                        scalars(nvr, n_values)?;
                        let (vrs, out) = (slice(vr, nvr, "valueReferences")?, slice_mut(values, nvr, "values")?);
                        let model_vrs = vrs
                            .iter()
                            .map(|&r| match M::fmi3_variable(r) {
                                Some(Fmi3Variable::String(var)) => Ok(var.vr),
                                _ => Err(unknown_vr("String", r)),
                            })
                            .collect::<Result<Vec<u32>, Error>>()?;
                        // The runtime keeps the strings until the next fmi3GetString on this instance.
                        for (slot, text) in out.iter_mut().zip(inst.get_strings(&model_vrs)?) {
                            *slot = text.as_ptr();
                        }
                        Ok(())
                    })
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetString(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                values: *const Fmi3String,
                n_values: usize,
            ) -> Fmi3Status {
                unsafe {
                    set::<M, _>(c, "fmi3SetString", (vr, nvr), (values, n_values), |inst, r, p| {
                        let var = match M::fmi3_variable(r) {
                            Some(Fmi3Variable::String(var)) => var,
                            _ => return Err(unknown_vr("String", r)),
                        };
                        let text = c_str(p).ok_or_else(|| refused(format!("`{}`: value is NULL or not UTF-8", var.name)))?;
                        inst.set_strings(&[var.vr], &[text])
                    })
                }
            }

            // The types this FMU has no variable of: empty calls succeed (in the states where
            // the call is allowed), any value reference is unknown. Binary's valueSizes is
            // never read or written, since no value reference is valid.
            $crate::fmi3_without_variables!(M;
                fmi3GetFloat32, fmi3SetFloat32, Fmi3Float32, "Float32";
                fmi3GetInt8, fmi3SetInt8, Fmi3Int8, "Int8";
                fmi3GetUInt8, fmi3SetUInt8, Fmi3UInt8, "UInt8";
                fmi3GetInt16, fmi3SetInt16, Fmi3Int16, "Int16";
                fmi3GetUInt16, fmi3SetUInt16, Fmi3UInt16, "UInt16";
                fmi3GetInt32, fmi3SetInt32, Fmi3Int32, "Int32";
                fmi3GetUInt32, fmi3SetUInt32, Fmi3UInt32, "UInt32";
                fmi3GetUInt64, fmi3SetUInt64, Fmi3UInt64, "UInt64";
                fmi3GetBoolean, fmi3SetBoolean, Fmi3Boolean, "Boolean";
                fmi3GetBinary(_value_sizes: *mut usize), fmi3SetBinary(_value_sizes: *const usize), Fmi3Binary, "Binary";
            );

            // -------------------------------------------------------- FMU state

            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFMUState(c: Fmi3Instance, state: *mut Fmi3FmuState) -> Fmi3Status {
                unsafe { run::<M, _>(c, "fmi3GetFMUState", ANY, String::new, |inst| c_glue::get_state(inst, state, "FMUState")) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFMUState(c: Fmi3Instance, state: Fmi3FmuState) -> Fmi3Status {
                unsafe { run::<M, _>(c, "fmi3SetFMUState", ANY, String::new, |inst| c_glue::set_state(inst, state)) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeFMUState(c: Fmi3Instance, state: *mut Fmi3FmuState) -> Fmi3Status {
                unsafe {
                    run::<M, _>(c, "fmi3FreeFMUState", ANY, String::new, |_| {
                        free_state::<M>(state);
                        Ok(())
                    })
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                c: Fmi3Instance,
                state: Fmi3FmuState,
                size: *mut usize,
            ) -> Fmi3Status {
                unsafe {
                    run::<M, _>(c, "fmi3SerializedFMUStateSize", ANY, String::new, |inst| {
                        *out(size, "size")? = c_glue::state_size(inst, state)?;
                        Ok(())
                    })
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                c: Fmi3Instance,
                state: Fmi3FmuState,
                bytes: *mut Fmi3Byte,
                size: usize,
            ) -> Fmi3Status {
                unsafe {
                    run::<M, _>(c, "fmi3SerializeFMUState", ANY, || format!("size={size}"), |inst| {
                        c_glue::serialize_state(inst, state, bytes, size)
                    })
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                c: Fmi3Instance,
                bytes: *const Fmi3Byte,
                size: usize,
                state: *mut Fmi3FmuState,
            ) -> Fmi3Status {
                unsafe {
                    run::<M, _>(c, "fmi3DeserializeFMUState", ANY, || format!("size={size}"), |inst| {
                        c_glue::deserialize_state(inst, bytes, size, state, "FMUState")
                    })
                }
            }

            // -------------------------------------------------------- derivatives

            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
                c: Fmi3Instance,
                unknowns: *const Fmi3ValueReference,
                n_unknowns: usize,
                knowns: *const Fmi3ValueReference,
                n_knowns: usize,
                seed: *const Fmi3Float64,
                n_seed: usize,
                sensitivity: *mut Fmi3Float64,
                n_sensitivity: usize,
            ) -> Fmi3Status {
                let details = || format!("nUnknowns={n_unknowns}, nKnowns={n_knowns}");
                unsafe {
                    run::<M, _>(c, "fmi3GetDirectionalDerivative", READABLE, details, |inst| {
                        if n_seed != n_knowns || n_sensitivity != n_unknowns {
                            return Err(refused(format!(
                                "nSeed = {n_seed} must equal nKnowns = {n_knowns} and nSensitivity = {n_sensitivity} nUnknowns = {n_unknowns} (scalars)"
                            )));
                        }
                        let unknown_vrs = float64_vrs::<M>(slice(unknowns, n_unknowns, "unknowns")?)?;
                        let known_vrs = float64_vrs::<M>(slice(knowns, n_knowns, "knowns")?)?;
                        let seed = slice(seed, n_seed, "seed")?;
                        let out = slice_mut(sensitivity, n_sensitivity, "sensitivity")?;
                        inst.directional_derivative(&unknown_vrs, &known_vrs, seed, out)
                    })
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(
                c: Fmi3Instance,
                vr: *const Fmi3ValueReference,
                nvr: usize,
                orders: *const Fmi3Int32,
                values: *mut Fmi3Float64,
                n_values: usize,
            ) -> Fmi3Status {
                unsafe {
                    run::<M, _>(c, "fmi3GetOutputDerivatives", STEP_OR_TERMINATED, || vr_list(vr, nvr), |inst| {
                        scalars(nvr, n_values)?;
                        let model_vrs = float64_vrs::<M>(slice(vr, nvr, "valueReferences")?)?;
                        let (orders, out) = (slice(orders, nvr, "orders")?, slice_mut(values, nvr, "values")?);
                        inst.output_derivatives(&model_vrs, orders, out)
                    })
                }
            }

            // -------------------------------------------------------- co-simulation

            #[no_mangle]
            pub unsafe extern "C" fn fmi3DoStep(
                c: Fmi3Instance,
                current_communication_point: Fmi3Float64,
                communication_step_size: Fmi3Float64,
                _no_set_fmu_state_prior: Fmi3Boolean,
                event_handling_needed: *mut Fmi3Boolean,
                terminate_simulation: *mut Fmi3Boolean,
                early_return: *mut Fmi3Boolean,
                last_successful_time: *mut Fmi3Float64,
            ) -> Fmi3Status {
                let details = || {
                    format!(
                        "currentCommunicationPoint={current_communication_point}, communicationStepSize={communication_step_size}"
                    )
                };
                unsafe {
                    run::<M, _>(c, "fmi3DoStep", STEP, details, |inst| {
                        let flags = [
                            (event_handling_needed, "eventHandlingNeeded"),
                            (terminate_simulation, "terminateSimulation"),
                            (early_return, "earlyReturn"),
                        ];
                        for (ptr, what) in flags {
                            if ptr.is_null() {
                                return Err(refused(format!("{what} is NULL")));
                            }
                        }
                        let last = out(last_successful_time, "lastSuccessfulTime")?;
                        // Never an event, never a request to stop, never an early return. Raw
                        // writes: the master may pass one flag variable for several of them.
                        for (ptr, _) in flags {
                            *ptr = FMI3_FALSE;
                        }
                        let result = inst.do_step(current_communication_point, communication_step_size);
                        *last = inst.time();
                        result
                    })
                }
            }

            // -------------------------------------------------------- refused in every state
            // Event mode, clocks, configuration mode, per-element dependencies, adjoint
            // derivatives, Model Exchange, Scheduled Execution.
            $crate::fmi3_refusing_functions!(M;
                NO_EVENT_MODE => fmi3EnterEventMode();
                NO_CLOCKS => fmi3GetClock(_vr: *const Fmi3ValueReference, _nvr: usize, _values: *mut Fmi3Clock);
                NO_CLOCKS => fmi3SetClock(_vr: *const Fmi3ValueReference, _nvr: usize, _values: *const Fmi3Clock);
                NO_PER_ELEMENT_DEPENDENCIES => fmi3GetNumberOfVariableDependencies(_vr: Fmi3ValueReference, _n: *mut usize);
                NO_PER_ELEMENT_DEPENDENCIES => fmi3GetVariableDependencies(_dependent: Fmi3ValueReference, _element_indices_of_dependent: *mut usize, _independents: *mut Fmi3ValueReference, _element_indices_of_independents: *mut usize, _dependency_kinds: *mut Fmi3DependencyKind, _n_dependencies: usize);
                NO_ADJOINT_DERIVATIVES => fmi3GetAdjointDerivative(_unknowns: *const Fmi3ValueReference, _n_unknowns: usize, _knowns: *const Fmi3ValueReference, _n_knowns: usize, _seed: *const Fmi3Float64, _n_seed: usize, _sensitivity: *mut Fmi3Float64, _n_sensitivity: usize);
                NO_STRUCTURAL_PARAMETERS => fmi3EnterConfigurationMode();
                NO_STRUCTURAL_PARAMETERS => fmi3ExitConfigurationMode();
                NO_CLOCKS => fmi3GetIntervalDecimal(_vr: *const Fmi3ValueReference, _nvr: usize, _intervals: *mut Fmi3Float64, _qualifiers: *mut Fmi3IntervalQualifier);
                NO_CLOCKS => fmi3GetIntervalFraction(_vr: *const Fmi3ValueReference, _nvr: usize, _counters: *mut Fmi3UInt64, _resolutions: *mut Fmi3UInt64, _qualifiers: *mut Fmi3IntervalQualifier);
                NO_CLOCKS => fmi3GetShiftDecimal(_vr: *const Fmi3ValueReference, _nvr: usize, _shifts: *mut Fmi3Float64);
                NO_CLOCKS => fmi3GetShiftFraction(_vr: *const Fmi3ValueReference, _nvr: usize, _counters: *mut Fmi3UInt64, _resolutions: *mut Fmi3UInt64);
                NO_CLOCKS => fmi3SetIntervalDecimal(_vr: *const Fmi3ValueReference, _nvr: usize, _intervals: *const Fmi3Float64);
                NO_CLOCKS => fmi3SetIntervalFraction(_vr: *const Fmi3ValueReference, _nvr: usize, _counters: *const Fmi3UInt64, _resolutions: *const Fmi3UInt64);
                NO_CLOCKS => fmi3SetShiftDecimal(_vr: *const Fmi3ValueReference, _nvr: usize, _shifts: *const Fmi3Float64);
                NO_CLOCKS => fmi3SetShiftFraction(_vr: *const Fmi3ValueReference, _nvr: usize, _counters: *const Fmi3UInt64, _resolutions: *const Fmi3UInt64);
                "providesEvaluateDiscreteStates = false: this FMU has no clocks" => fmi3EvaluateDiscreteStates();
                NO_EVENT_MODE => fmi3UpdateDiscreteStates(_discrete_states_need_update: *mut Fmi3Boolean, _terminate_simulation: *mut Fmi3Boolean, _nominals_changed: *mut Fmi3Boolean, _values_changed: *mut Fmi3Boolean, _next_event_time_defined: *mut Fmi3Boolean, _next_event_time: *mut Fmi3Float64);
                NOT_MODEL_EXCHANGE => fmi3EnterContinuousTimeMode();
                NOT_MODEL_EXCHANGE => fmi3CompletedIntegratorStep(_no_set_fmu_state_prior: Fmi3Boolean, _enter_event_mode: *mut Fmi3Boolean, _terminate_simulation: *mut Fmi3Boolean);
                NOT_MODEL_EXCHANGE => fmi3SetTime(_time: Fmi3Float64);
                NOT_MODEL_EXCHANGE => fmi3SetContinuousStates(_states: *const Fmi3Float64, _n: usize);
                NOT_MODEL_EXCHANGE => fmi3GetContinuousStateDerivatives(_derivatives: *mut Fmi3Float64, _n: usize);
                NOT_MODEL_EXCHANGE => fmi3GetEventIndicators(_indicators: *mut Fmi3Float64, _n: usize);
                NOT_MODEL_EXCHANGE => fmi3GetContinuousStates(_states: *mut Fmi3Float64, _n: usize);
                NOT_MODEL_EXCHANGE => fmi3GetNominalsOfContinuousStates(_nominals: *mut Fmi3Float64, _n: usize);
                NOT_MODEL_EXCHANGE => fmi3GetNumberOfEventIndicators(_n: *mut usize);
                NOT_MODEL_EXCHANGE => fmi3GetNumberOfContinuousStates(_n: *mut usize);
                "Step Mode is entered by fmi3ExitInitializationMode: this FMU has no event mode (hasEventMode = false)" => fmi3EnterStepMode();
                NOT_SCHEDULED_EXECUTION => fmi3ActivateModelPartition(_clock_reference: Fmi3ValueReference, _activation_time: Fmi3Float64);
            );
        }
        pub use fmi3_functions::*;
    };
}

/// For `export_fmi3!`: functions that refuse in every state, `reason => name(arguments)`.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_refusing_functions {
    ($model:ty; $($reason:expr => $name:ident($($arg:ident: $t:ty),*);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: Fmi3Instance, $($arg: $t),*) -> Fmi3Status {
            let _ = ($($arg),*);
            // SAFETY: the master's instance handle.
            unsafe { unsupported::<$model>(c, stringify!($name), $reason) }
        }
    )*};
}

/// For `export_fmi3!`: getter and setter pairs of a type without variables, with the extra
/// arguments of each before the values.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_without_variables {
    ($model:ty; $($get:ident$(($($get_arg:ident: $get_t:ty),*))?, $set:ident$(($($set_arg:ident: $set_t:ty),*))?, $t:ty, $kind:literal;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            nvr: usize,
            $($($get_arg: $get_t,)*)?
            values: *mut $t,
            n_values: usize,
        ) -> Fmi3Status {
            // SAFETY: the master's arguments, checked by `get`.
            unsafe { get::<$model, _, ()>(c, stringify!($get), (vr, nvr), (values, n_values), |_, r, _| Err(unknown_vr($kind, r))) }
        }

        #[no_mangle]
        pub unsafe extern "C" fn $set(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            nvr: usize,
            $($($set_arg: $set_t,)*)?
            values: *const $t,
            n_values: usize,
        ) -> Fmi3Status {
            // SAFETY: the master's arguments, checked by `set`.
            unsafe { set::<$model, _>(c, stringify!($set), (vr, nvr), (values, n_values), |_, r, _| Err(unknown_vr($kind, r))) }
        }
    )*};
}

// This crate's FMU: the coupler.
#[cfg(feature = "fmi3")]
crate::export_fmi3!(crate::coupler::Coupler);
