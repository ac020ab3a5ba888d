//! The closed-loop simulation: `Experiment` (a preset and its overrides), `Simulation` (a run
//! advanced in chunks with the GIL released, recording columns and optionally an MCAP log),
//! `SimResult` (the columns as numpy arrays, the outcome, the counters, the Table I numbers) and
//! `simulate_many` (many runs in parallel with rayon; the parallel map is all it adds).

use std::path::PathBuf;
use std::sync::Mutex;

use numpy::{PyArray1, PyArray2};
use pathfollow_core::coils::{CoilRig, CoilSystem, RigModel};
use pathfollow_core::control::{SlipStrategy, SpeedSource};
use pathfollow_core::experiments::{self, Experiment, PaperErrors};
use pathfollow_core::guidance::{Baseline, BaselineLaw};
use pathfollow_core::log::LoggerOptions;
use pathfollow_core::path::AnyPath;
use pathfollow_core::sim::{
    Actuation, ControlSample, Disturbances, ErrorStatistics, ErrorTable, LogObserver, Observer,
    Outcome, PhysicsSample, Recorder, SimConfig, Simulation, Summary,
};
use pathfollow_core::swimmer::SwimmerParams;
use pathfollow_core::tuning::{INTEGRAL_LIMIT, INTEGRAL_PLANES, Robust};
use pathfollow_core::vision::StereoCamera;
use pathfollow_core::{Error, Gains, Vector3};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList, PyTuple};
use rayon::prelude::*;

use crate::coil_system::PyCoilSystem;
use crate::control::PyGains;
use crate::convert::{Seed, Threads, array_n3};
use crate::disturbances::{PyDisturbances, parse_disturbances};
use crate::errors::{IntoPyResult, input_error, to_py};
use crate::paths::{PathArgs, PyPath, path_object};
use crate::physics::{PyStereoCamera, PySwimmer};
use crate::settings::{
    Keywords, Value, deprecated_estimate_slip, integral_planes_name, parse_slip,
};
use pathfollow_core::log::reference_points;

// The physics rows are recorded every `physics_period = 0.01` s by default (the internal steps
// are at 1 kHz): 100 Hz keeps 30+ points per turn of the 2.6-3 Hz field, like the log. (Spelt
// out in the signatures: pyo3 renders a constant there as `...`.)

/// What an experiment is built from: a preset's lab (`experiments::lab_with`) for a path,
/// gains, field frequency, swimmer and camera, then the remaining overrides.
#[derive(Clone, Debug, PartialEq)]
struct Recipe {
    path: AnyPath,
    /// What `path` was built from (for pickling).
    path_args: PathArgs,
    gains: Gains,
    frequency: f64,
    swimmer: SwimmerParams,
    /// The lab's disturbances as given (the swimmer's own part comes with a `Swimmer`).
    disturbances: Disturbances,
    /// The factor on their levels ([`Disturbances::scaled`]).
    disturbance_scale: f64,
    /// The controller's model (`None`: the true swimmer).
    controller_model: Option<SwimmerParams>,
    /// The gravity and lag feedforwards (the slip feedforward is the `slip` keyword's
    /// "feedforward" strategy, or with the observer `observer_prior`).
    gravity_feedforward: bool,
    lag_compensation: bool,
    /// With the slip observer: the controller model's slip along the path as its prior
    /// (`feedforward={"slip": True}` with `slip="observer"`).
    observer_prior: bool,
    camera: StereoCamera,
    coils: Option<CoilSystem>,
    /// An N-coil rig driven instead of the pairs (`Experiment.replace(coils="eight_coil")`).
    rig: Option<CoilRig>,
    seed: u64,
    duration: Option<f64>,
    /// Controller keywords set explicitly, in the order given (the deprecated `estimate_slip`
    /// stored as the `slip` it means).
    controller: Vec<(String, Value)>,
    /// The baseline guidance law in place of the chained law's axis (`None`: the chained law).
    guidance: Option<BaselineLaw>,
}

/// The keywords that fix the slip's value, which the feedforward would overwrite.
const SLIP_VALUES: [&str; 4] = ["alpha", "beta", "alpha_dot", "beta_dot"];

/// A feedforward dict's keys (`Experiment.replace(feedforward=...)`).
const FEEDFORWARD_KEYS: [&str; 3] = ["slip", "gravity", "lag"];

impl Recipe {
    /// The slip strategy the keywords ask for: the last `slip` given, else the presets'
    /// feedforward.
    fn slip_strategy(&self) -> PyResult<SlipStrategy> {
        match self.controller.iter().rev().find(|(n, _)| n == "slip") {
            Some((_, Value::Text(name))) => parse_slip(name),
            Some((_, other)) => Err(input_error(
                "slip",
                format!("controller setting slip must be a string, got {other:?}"),
            )),
            None => Ok(SlipStrategy::Feedforward),
        }
    }

    fn build(&self) -> PyResult<SimConfig<AnyPath>> {
        let mut c = experiments::lab_with_model(
            self.path.clone(),
            self.gains,
            self.frequency,
            self.swimmer,
            self.controller_model,
            self.camera,
        )
        .py()?;
        c.actuation = Actuation {
            gravity_feedforward: self.gravity_feedforward,
            lag_compensation: self.lag_compensation,
        };
        c.disturbances = self.disturbances.scaled(self.disturbance_scale).py()?;
        if let Some(coils) = self.coils {
            c.coils = coils;
        }
        c.rig = self.rig;
        c.seed = self.seed;
        if let Some(duration) = self.duration {
            c.duration = duration;
        }
        if !self.controller.is_empty() {
            let mut keywords = Keywords::from_settings(&c.controller, c.slip_feedforward);
            for (name, value) in &self.controller {
                keywords.set(name, value)?;
            }
            if keywords.slip == SlipStrategy::Feedforward
                && let Some((name, _)) = self
                    .controller
                    .iter()
                    .find(|(n, _)| SLIP_VALUES.contains(&n.as_str()))
            {
                return Err(input_error(
                    name,
                    format!(
                        "controller {name} has no effect with slip='feedforward' (the \
                         preset's strategy: the controller model's slip along the path sets \
                         alpha and beta before every step); add 'slip': 'constant' to fix \
                         them, or 'exteroceptive' / 'observer' to start an estimate from them"
                    ),
                ));
            }
            c.controller = keywords.settings();
            c.slip_feedforward = keywords.slip == SlipStrategy::Feedforward
                || (keywords.slip == SlipStrategy::Observer && self.observer_prior);
            c.slip_truth = keywords.slip == SlipStrategy::Truth;
            c.controller.validate().py()?;
        }
        c.guidance = self.guidance.map(Baseline::new);
        c.check_knowledge().py()?;
        Ok(c)
    }
}

/// `controller_model=` of `Experiment.replace`: not given (keep the experiment's), `None` (the
/// controller's model is the true swimmer) or a `Swimmer` (its parameters; its disturbances
/// are no part of a model).
#[allow(clippy::large_enum_variant)] // one per call, never stored
pub enum ModelArgument {
    Unchanged,
    TrueSwimmer,
    Model(SwimmerParams),
}

impl<'a, 'py> FromPyObject<'a, 'py> for ModelArgument {
    type Error = PyErr;
    fn extract(obj: pyo3::Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        if obj.is_none() {
            return Ok(Self::TrueSwimmer);
        }
        match obj.cast::<PySwimmer>() {
            Ok(swimmer) => Ok(Self::Model(swimmer.get().params)),
            Err(_) => Err(input_error(
                "controller_model",
                "controller_model must be a pathfollow.Swimmer (the controller's model of the \
                 swimmer) or None (the model is the true swimmer)"
                    .to_owned(),
            )),
        }
    }
}

/// A simulated experiment: a preset of the paper's section V (`Experiment.helix()`,
/// `Experiment.inclined_sinusoid()`, also `pathfollow.experiments`) with any overrides
/// (`replace`). Immutable; pass it to `pathfollow.simulate` or `simulate_many`.
#[pyclass(frozen, module = "pathfollow", name = "Experiment")]
#[derive(Clone)]
pub struct PyExperiment {
    name: &'static str,
    paper: PaperErrors,
    recipe: Recipe,
    config: SimConfig<AnyPath>,
}

/// The name and paper errors of the preset a pickle names (without building the preset).
fn preset_identity(name: &str) -> PyResult<(&'static str, PaperErrors)> {
    experiments::preset_identity(name).ok_or_else(|| {
        input_error(
            "experiment",
            format!("unknown experiment {name:?} in a pickle"),
        )
    })
}

impl PyExperiment {
    /// The simulation configuration (for the virtual lab).
    pub(crate) fn config(&self) -> &SimConfig<AnyPath> {
        &self.config
    }

    /// The preset's name.
    pub(crate) fn name_str(&self) -> &'static str {
        self.name
    }

    /// The experiment of preset `name` (with the `paper` errors) that `recipe` builds.
    fn built(name: &'static str, paper: PaperErrors, recipe: Recipe) -> PyResult<Self> {
        let config = recipe.build()?;
        Ok(Self {
            name,
            paper,
            recipe,
            config,
        })
    }

    fn from_preset(preset: Experiment<AnyPath>) -> PyResult<Self> {
        let c = &preset.config;
        let recipe = Recipe {
            path: c.path.clone(),
            path_args: PathArgs::of(&c.path),
            gains: c.gains,
            frequency: c.controller.field.frequency,
            swimmer: c.swimmer,
            disturbances: c.disturbances,
            disturbance_scale: 1.0,
            controller_model: c.controller_model,
            gravity_feedforward: c.actuation.gravity_feedforward,
            lag_compensation: c.actuation.lag_compensation,
            observer_prior: false,
            camera: c.camera,
            coils: None,
            rig: None,
            seed: c.seed,
            duration: None,
            controller: Vec::new(),
            guidance: c.guidance.map(|b| b.law),
        };
        Self::built(preset.name, preset.paper, recipe)
    }
}

#[pymethods]
impl PyExperiment {
    /// The helix experiment (section V.A): a 10 mm radius, 15 mm pitch, 2-turn helix in the
    /// beaker, f = 2.6 Hz, the paper's helix gains (see the core's `experiments` docs).
    #[staticmethod]
    fn helix() -> PyResult<Self> {
        Self::from_preset(experiments::helix().py()?.into_any())
    }

    /// The inclined-sinusoid experiment (section V.B): 2.5 mm amplitude, 30 mm wavelength,
    /// 1.5 periods climbing at 0.25 rad, f = 3 Hz, the paper's sinusoid gains.
    #[staticmethod]
    fn inclined_sinusoid() -> PyResult<Self> {
        Self::from_preset(experiments::inclined_sinusoid().py()?.into_any())
    }

    /// The same experiment with some parts replaced. `path`, `swimmer` and `camera` (and a
    /// `controller` `frequency`) rebuild the preset's lab around them: the start pose 0.1 mm
    /// off the path, the model's speed and slip, the unit steering gain, the controller's
    /// period and the time limit follow, as in the preset. `gains`, `coils`, `seed` and
    /// `duration` (s) replace theirs; `controller` is a dict of `Controller` keywords applied
    /// last (kept across later `replace` calls). The swimmer's disturbances (drift, noise,
    /// wall) come with it. `disturbances` (`"ideal"`, `"beaker"` or a `Disturbances`) replaces
    /// the lab's, the swimmer's part included (after `swimmer`); `disturbance_scale` (>= 0)
    /// sets the factor on their levels (not cumulative: it replaces the previous factor).
    ///
    /// Truth and belief: `swimmer` is the true swimmer, which only the simulated physics
    /// reads; `controller_model` (a `Swimmer`, or `None`: the model is the true swimmer, a
    /// perfectly calibrated lab, the presets' default) is what the controller knows: its
    /// initial speed and slip, the unit steering gain and every feedforward come from it.
    /// `feedforward` switches them (a partial dict updates only the keys given): `"slip"` the
    /// model's slip along the path (the same as `controller={"slip": "feedforward"}`; `False`
    /// makes the slip constant at the model's value at the start), `"gravity"` the model's
    /// gravity turn, `"lag"` the magnet's lag compensation. With `slip="observer"` the slip
    /// feedforward is the observer's prior (it then estimates the model's error). A slip
    /// feedforward with the exteroceptive strategy, or `alpha`/`beta` with the feedforward, is
    /// refused (`InputError`).
    /// `controller={"slip": "truth"}` is the oracle of the analysis: the controller is told the
    /// true pose and slip at every frame (only a simulation can; `Controller` and the lab
    /// refuse it).
    ///
    /// `guidance` picks the law that gives the desired axis: `"chained"` (default, the paper's
    /// law) or a baseline of `pathfollow.baselines` at its default parameters, `"carrot"`
    /// (carrot pursuit), `"ilos"` (3D integral line of sight) or `"gvf"` (the guiding vector
    /// field): its axis goes through the same heading stage, actuation layer, coils and
    /// swimmer; the chained controller still steps for the statistics and the path's end.
    #[pyo3(signature = (
        *, path=None, gains=None, swimmer=None, coils=None, camera=None, controller=None,
        seed=None, duration=None, disturbances=None, disturbance_scale=None,
        controller_model=ModelArgument::Unchanged, feedforward=None, tuning=None, guidance=None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn replace(
        &self,
        py: Python<'_>,
        path: Option<&Bound<'_, PyPath>>,
        gains: Option<&Bound<'_, PyGains>>,
        swimmer: Option<&Bound<'_, PySwimmer>>,
        coils: Option<&Bound<'_, PyAny>>,
        camera: Option<&Bound<'_, PyStereoCamera>>,
        controller: Option<&Bound<'_, PyDict>>,
        seed: Option<Seed>,
        duration: Option<f64>,
        disturbances: Option<&Bound<'_, PyAny>>,
        disturbance_scale: Option<f64>,
        controller_model: ModelArgument,
        feedforward: Option<&Bound<'_, PyDict>>,
        tuning: Option<&str>,
        guidance: Option<&str>,
    ) -> PyResult<Self> {
        let mut recipe = self.recipe.clone();
        if let Some(name) = guidance {
            recipe.guidance = parse_guidance(name)?;
        }
        match controller_model {
            ModelArgument::Unchanged => {}
            ModelArgument::TrueSwimmer => recipe.controller_model = None,
            ModelArgument::Model(params) => recipe.controller_model = Some(params),
        }
        if let Some(p) = path {
            recipe.path = p.get().inner.clone();
            recipe.path_args = p.get().args.clone();
        }
        if let Some(g) = gains {
            recipe.gains = g.get().0;
        }
        if let Some(s) = swimmer {
            recipe.swimmer = s.get().params;
            recipe.disturbances.swimmer = s.get().disturbances;
        }
        if let Some(d) = disturbances {
            recipe.disturbances = parse_disturbances(d)?;
        }
        if let Some(scale) = disturbance_scale {
            // Checked now, so that a bad value fails where it was given.
            Disturbances::ideal().scaled(scale).py()?;
            recipe.disturbance_scale = scale;
        }
        if let Some(c) = coils.filter(|c| !c.is_none()) {
            (recipe.coils, recipe.rig) = coil_choice(c)?;
        }
        if let Some(c) = camera {
            recipe.camera = c.get().0;
        }
        if let Some(d) = duration {
            // Checked now (the core checks it again when the run starts), so that a bad value
            // fails where it was given.
            if !(d.is_finite() && d > 0.0) {
                return Err(to_py(Error::OutOfRange {
                    name: "duration (s)",
                    value: d,
                    expected: "finite and > 0",
                }));
            }
            recipe.duration = Some(d);
        }
        if let Some(Seed(s)) = seed {
            recipe.seed = s;
        }
        // The slip strategy this call's controller dict names, if any.
        let mut given_slip: Option<SlipStrategy> = None;
        if let Some(settings) = controller {
            let mut deprecated: Option<bool> = None;
            for (key, value) in settings.iter() {
                let name: String = key.extract()?;
                let value = Value::from_py(&value)?;
                if let ("frequency", Value::Number(f)) = (name.as_str(), &value) {
                    recipe.frequency = *f;
                }
                match (name.as_str(), &value) {
                    ("estimate_slip", Value::Flag(flag)) => {
                        deprecated = Some(*flag);
                        continue;
                    }
                    ("estimate_slip", Value::Nothing) => continue,
                    ("slip", Value::Text(text)) => given_slip = Some(parse_slip(text)?),
                    _ => {}
                }
                recipe.controller.retain(|(n, _)| *n != name);
                recipe.controller.push((name, value));
            }
            if let Some(flag) = deprecated {
                let asked = given_slip.unwrap_or(SlipStrategy::Constant);
                let strategy = deprecated_estimate_slip(py, flag, asked)?;
                if flag {
                    given_slip = Some(strategy);
                    set_slip(&mut recipe, strategy);
                }
            }
        }
        if let Some(flags) = feedforward {
            for (key, value) in flags.iter() {
                let name: String = key.extract()?;
                if !FEEDFORWARD_KEYS.contains(&name.as_str()) {
                    return Err(input_error(
                        "feedforward",
                        format!(
                            "unknown feedforward '{name}': expected 'slip', 'gravity' or 'lag'"
                        ),
                    ));
                }
                let Ok(flag) = value.cast::<pyo3::types::PyBool>().map(|b| b.is_true()) else {
                    return Err(input_error(
                        "feedforward",
                        format!("feedforward '{name}' must be True or False"),
                    ));
                };
                match name.as_str() {
                    "gravity" => recipe.gravity_feedforward = flag,
                    "lag" => recipe.lag_compensation = flag,
                    _ => {
                        let current = recipe.slip_strategy()?;
                        // The observer takes the slip feedforward as its prior.
                        if given_slip.unwrap_or(current) == SlipStrategy::Observer {
                            recipe.observer_prior = flag;
                        } else {
                            let strategy = slip_with_feedforward(flag, current, given_slip)?;
                            set_slip(&mut recipe, strategy);
                        }
                    }
                }
            }
        }
        if let Some(name) = tuning {
            apply_tuning(
                &mut recipe,
                self.name,
                name,
                gains.is_some(),
                controller,
                feedforward,
            )?;
        }
        Self::built(self.name, self.paper, recipe)
    }

    /// The same experiment in a lab that does not know its swimmer exactly (the core's
    /// `experiments::mismatched_swimmer` of this experiment's swimmer): the true swimmer's head
    /// 10 % denser and its magnetisation 5 deg off, under Stokes drag; the controller's model
    /// the nominal swimmer under RFT drag. Everything else is kept.
    fn mismatched_swimmer(&self) -> PyResult<Self> {
        let (truth, model) = experiments::mismatched_swimmer(&self.recipe.swimmer);
        let mut recipe = self.recipe.clone();
        recipe.swimmer = truth;
        recipe.controller_model = Some(model);
        Self::built(self.name, self.paper, recipe)
    }

    /// Short name: `"helix"` or `"inclined_sinusoid"`.
    #[getter]
    fn name(&self) -> &'static str {
        self.name
    }
    /// The reference path.
    #[getter]
    fn path<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyPath>> {
        path_object(py, self.recipe.path.clone(), self.recipe.path_args.clone())
    }
    /// The gains.
    #[getter]
    fn gains(&self) -> PyGains {
        PyGains(self.config.gains)
    }
    /// The swimmer (with its disturbances).
    #[getter]
    fn swimmer(&self) -> PyResult<PySwimmer> {
        PySwimmer::from_core(self.config.swimmer, self.recipe.disturbances.swimmer)
    }
    /// The lab's disturbances as given to `replace` (default `Disturbances.ideal()`); the run
    /// uses them scaled by `disturbance_scale`.
    #[getter]
    fn disturbances(&self) -> PyDisturbances {
        PyDisturbances(self.recipe.disturbances)
    }
    /// The factor on the disturbances' levels (default 1).
    #[getter]
    fn disturbance_scale(&self) -> f64 {
        self.recipe.disturbance_scale
    }
    /// The coils.
    #[getter]
    fn coils(&self) -> PyCoilSystem {
        PyCoilSystem(self.config.coils, self.config.rig.map(RigModel::Windings))
    }
    /// The camera (its seed is replaced by the run's).
    #[getter]
    fn camera(&self) -> PyStereoCamera {
        PyStereoCamera(self.config.camera)
    }
    /// The controller's settings as `Controller` keywords (a dict; `slip` names the
    /// strategy).
    #[getter]
    fn controller<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mut keywords =
            Keywords::from_settings(&self.config.controller, self.config.slip_feedforward);
        keywords.slip = self.config.slip_strategy();
        keywords.to_dict(py)
    }
    /// The guidance law: `"chained"` or a baseline's name (`"carrot"`, `"ilos"`, `"gvf"`).
    #[getter]
    fn guidance(&self) -> &'static str {
        self.config.guidance.map_or("chained", |b| b.law.name())
    }
    /// The controller's model of the swimmer (a `Swimmer`, no disturbances), or `None`: the
    /// model is the true swimmer (`swimmer`).
    #[getter]
    fn controller_model(&self) -> PyResult<Option<PySwimmer>> {
        self.config
            .controller_model
            .map(|p| PySwimmer::from_core(p, pathfollow_core::swimmer::Disturbances::default()))
            .transpose()
    }
    /// Which feedforwards of the controller model are on: `{"slip": bool, "gravity": bool,
    /// "lag": bool}`.
    #[getter]
    fn feedforward<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("slip", self.config.slip_feedforward)?;
        d.set_item("gravity", self.config.actuation.gravity_feedforward)?;
        d.set_item("lag", self.config.actuation.lag_compensation)?;
        Ok(d)
    }
    /// Field frequency (Hz).
    #[getter]
    fn frequency(&self) -> f64 {
        self.config.controller.field.frequency
    }
    /// Seed of every random stream.
    #[getter]
    fn seed(&self) -> u64 {
        self.config.seed
    }
    /// Time limit (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.config.duration
    }
    /// Internal step (s).
    #[getter]
    fn time_step(&self) -> f64 {
        self.config.time_step
    }
    /// The paper's Table I row: `(rms, sd)`, each `(d_y (µm), d_z (µm), theta_de (rad),
    /// theta_ie (rad))`.
    #[getter]
    fn paper(&self) -> ([f64; 4], [f64; 4]) {
        (self.paper.rms, self.paper.sd)
    }
    /// The whole configuration as JSON (as the log's `config.json`).
    #[getter]
    fn config_json(&self) -> String {
        self.config.to_json()
    }

    /// Pickling: the preset's name and every part of the recipe, rebuilt by `_restore`.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let e = slf.get();
        let r = &e.recipe;
        let path = path_object(py, r.path.clone(), r.path_args.clone())?;
        let swimmer = PySwimmer::from_core(r.swimmer, r.disturbances.swimmer)?;
        let controller = PyList::empty(py);
        for (name, value) in &r.controller {
            controller.append((name, value.to_py(py)?))?;
        }
        let args = (
            e.name,
            path,
            PyGains(r.gains),
            r.frequency,
            swimmer,
            PyStereoCamera(r.camera),
            r.coils.map(PyCoilSystem::pairs),
            r.seed,
            r.duration,
            controller,
            (PyDisturbances(r.disturbances), r.disturbance_scale),
            (
                r.controller_model
                    .map(|p| {
                        PySwimmer::from_core(p, pathfollow_core::swimmer::Disturbances::default())
                    })
                    .transpose()?,
                vec![r.gravity_feedforward, r.lag_compensation, r.observer_prior],
                r.rig.as_ref().map(rig_state).transpose()?,
            ),
        )
            .into_pyobject(py)?;
        // (A thirteenth element: pyo3 converts tuples of up to twelve.)
        let mut items: Vec<Bound<'py, PyAny>> = args.iter().collect();
        items.push(
            r.guidance
                .map(|law| law.name())
                .into_pyobject(py)?
                .into_any(),
        );
        let args = PyTuple::new(py, items)?;
        Ok((slf.get_type().getattr("_restore")?, args))
    }

    /// The experiment `__reduce__` describes (for pickle only).
    #[staticmethod]
    #[pyo3(signature = (
        name, path, gains, frequency, swimmer, camera, coils, seed, duration, controller, lab,
        knowledge=(None, vec![true, true], None), guidance=None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn _restore(
        name: &str,
        path: &Bound<'_, PyPath>,
        gains: &Bound<'_, PyGains>,
        frequency: f64,
        swimmer: &Bound<'_, PySwimmer>,
        camera: &Bound<'_, PyStereoCamera>,
        coils: Option<&Bound<'_, PyCoilSystem>>,
        seed: u64,
        duration: Option<f64>,
        controller: Vec<(String, Bound<'_, PyAny>)>,
        lab: (Bound<'_, PyDisturbances>, f64),
        knowledge: Knowledge<'_>,
        guidance: Option<&str>,
    ) -> PyResult<Self> {
        let (disturbances, disturbance_scale) = lab;
        let (controller_model, feedforward, rig) = knowledge;
        let (name, paper) = preset_identity(name)?;
        let recipe = Recipe {
            path: path.get().inner.clone(),
            path_args: path.get().args.clone(),
            gains: gains.get().0,
            frequency,
            swimmer: swimmer.get().params,
            disturbances: Disturbances {
                swimmer: swimmer.get().disturbances,
                ..disturbances.get().0
            },
            disturbance_scale,
            controller_model: controller_model.map(|m| m.get().params),
            gravity_feedforward: feedforward.first().copied().unwrap_or(true),
            lag_compensation: feedforward.get(1).copied().unwrap_or(true),
            observer_prior: feedforward.get(2).copied().unwrap_or(false),
            camera: camera.get().0,
            coils: coils.map(|c| c.get().0),
            rig: rig
                .map(|(name, limits)| rig_from_state(&name, &limits))
                .transpose()?,
            seed,
            duration,
            controller: controller
                .iter()
                .map(|(n, v)| Ok((n.clone(), Value::from_py(v)?)))
                .collect::<PyResult<_>>()?,
            guidance: match guidance {
                Some(name) => parse_guidance(name)?,
                None => None,
            },
        };
        Self::built(name, paper, recipe)
    }

    /// Equal when built from the same preset with the same parts.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let py = other.py();
        Ok(match other.cast::<PyExperiment>() {
            Ok(o) => {
                let o = o.get();
                (self.name == o.name && self.recipe == o.recipe)
                    .into_pyobject(py)?
                    .to_owned()
                    .into_any()
                    .unbind()
            }
            Err(_) => py.NotImplemented(),
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Experiment({:?}, seed={}, duration={:?}, frequency={:?}, slip={:?}, \
             controller_model={})",
            self.name,
            self.config.seed,
            self.config.duration,
            self.config.controller.field.frequency,
            self.config.slip_strategy().name(),
            if self.config.controller_model.is_some() {
                "Swimmer(...)"
            } else {
                "None"
            }
        )
    }
}

/// The guidance law called `name`: `None` for `"chained"`, else a baseline at its defaults.
fn parse_guidance(name: &str) -> PyResult<Option<BaselineLaw>> {
    match name {
        "chained" => Ok(None),
        _ => BaselineLaw::from_name(name).map(Some).ok_or_else(|| {
            input_error(
                "guidance",
                format!("guidance must be 'chained', 'carrot', 'ilos' or 'gvf', got '{name}'"),
            )
        }),
    }
}

/// Records the slip strategy `strategy` as the experiment's `slip` keyword.
/// `Experiment.replace(tuning=...)`: `"paper"` the paper's gains of the preset with the
/// constant slip; `"robust"` the core's [`Robust`] configuration for the experiment as it stands
/// (the model's speed, the camera's period and latency), the slip observer with its rates, the
/// integral action, and the model's gravity and lag feedforward. What this call's `gains`,
/// `controller` and `feedforward` name explicitly is kept.
fn apply_tuning(
    recipe: &mut Recipe,
    preset: &str,
    tuning: &str,
    gains_given: bool,
    controller: Option<&Bound<'_, PyDict>>,
    feedforward: Option<&Bound<'_, PyDict>>,
) -> PyResult<()> {
    let named = |dict: Option<&Bound<'_, PyDict>>, key: &str| -> PyResult<bool> {
        dict.map_or(Ok(false), |d| d.contains(key))
    };
    let (gains, keywords): (Gains, Vec<(&str, Value)>) = match tuning {
        "paper" => (
            if preset == "helix" {
                Gains::paper_helix()
            } else {
                Gains::paper_sinusoid()
            },
            vec![("slip", Value::Text("constant".to_owned()))],
        ),
        "robust" => {
            let config = recipe.build()?;
            let speed = match config.controller.speed {
                SpeedSource::Known(v) => v,
                SpeedSource::Estimated { initial, .. } => initial,
            };
            let robust = Robust::for_path(
                &config.path,
                speed,
                config.camera.period(),
                config.camera.latency,
            )
            .py()?;
            // The preset caps the turn rate from the true swimmer; the robust configuration
            // takes the cap from the model (the same share of its largest turn rate).
            let model = pathfollow_core::swimmer::Swimmer::new(
                &config.model_params(),
                &pathfollow_core::swimmer::Disturbances::default(),
            )
            .py()?;
            let cap = pathfollow_core::control::DEFAULT_MAX_TURN_RATE.min(
                experiments::TURN_RATE_SHARE
                    * model.max_turn_rate(config.controller.field.amplitude),
            );
            if !named(feedforward, "gravity")? {
                recipe.gravity_feedforward = true;
            }
            if !named(feedforward, "lag")? {
                recipe.lag_compensation = true;
            }
            (
                robust.gains,
                vec![
                    ("slip", Value::Text("observer".to_owned())),
                    (
                        "observer_bandwidth",
                        Value::Number(robust.observer.bandwidth),
                    ),
                    ("estimate_slip_rates", Value::Flag(true)),
                    ("max_turn_rate", Value::Number(cap)),
                    (
                        "integral_length",
                        robust
                            .integral
                            .map_or(Value::Nothing, |i| Value::Number(i.length)),
                    ),
                    (
                        "integral_limit",
                        Value::Number(robust.integral.map_or(INTEGRAL_LIMIT, |i| i.limit)),
                    ),
                    (
                        "integral_planes",
                        Value::Text(
                            integral_planes_name(
                                robust.integral.map_or(INTEGRAL_PLANES, |i| i.planes),
                            )
                            .to_owned(),
                        ),
                    ),
                ],
            )
        }
        other => {
            return Err(input_error(
                "tuning",
                format!("unknown tuning '{other}': expected 'paper' or 'robust'"),
            ));
        }
    };
    if !gains_given {
        recipe.gains = gains;
    }
    for (name, value) in keywords {
        if !named(controller, name)? {
            recipe.controller.retain(|(n, _)| n != name);
            recipe.controller.push((name.to_owned(), value));
        }
    }
    Ok(())
}

fn set_slip(recipe: &mut Recipe, strategy: SlipStrategy) {
    recipe.controller.retain(|(n, _)| n != "slip");
    recipe
        .controller
        .push(("slip".to_owned(), Value::Text(strategy.name().to_owned())));
}

/// The slip strategy after `feedforward={"slip": flag}` on an experiment whose strategy is
/// `current`, `given` the one this call's controller dict names (not the observer, whose prior
/// it is): the feedforward is the "feedforward" strategy; switching it on with the
/// exteroceptive estimator, or a dict that says otherwise, is refused; switching it off makes
/// the slip constant.
fn slip_with_feedforward(
    flag: bool,
    current: SlipStrategy,
    given: Option<SlipStrategy>,
) -> PyResult<SlipStrategy> {
    let conflict = |named: SlipStrategy| {
        input_error(
            "feedforward",
            format!(
                "feedforward={{'slip': {}}} conflicts with slip='{}': {}",
                if flag { "True" } else { "False" },
                named.name(),
                if flag {
                    "the slip feedforward sets the angles that strategy estimates; choose one \
                     (controller={'slip': 'feedforward'} is the feedforward)"
                } else {
                    "slip='feedforward' is the slip feedforward; give one of the two"
                }
            ),
        )
    };
    match (flag, given, current) {
        (true, Some(g), _) if g != SlipStrategy::Feedforward => Err(conflict(g)),
        (true, None, c @ SlipStrategy::Exteroceptive) => Err(conflict(c)),
        (true, _, _) => Ok(SlipStrategy::Feedforward),
        (false, Some(SlipStrategy::Feedforward), _) => Err(conflict(SlipStrategy::Feedforward)),
        (false, _, SlipStrategy::Feedforward) => Ok(SlipStrategy::Constant),
        (false, _, c) => Ok(c),
    }
}

/// The recorder and, if logging, the log: the observer of a run.
struct RunObserver<'a> {
    recorder: &'a mut Recorder,
    log: Option<&'a mut LogObserver>,
}

impl Observer for RunObserver<'_> {
    fn on_control(&mut self, sample: &ControlSample) -> Result<(), Error> {
        self.recorder.on_control(sample)?;
        match &mut self.log {
            Some(log) => log.on_control(sample),
            None => Ok(()),
        }
    }
    fn on_sample(&mut self, sample: &PhysicsSample) -> Result<(), Error> {
        self.recorder.on_sample(sample)?;
        match &mut self.log {
            Some(log) => log.on_sample(sample),
            None => Ok(()),
        }
    }
    fn on_finish(&mut self, outcome: &Outcome, summary: &Summary) -> Result<(), Error> {
        self.recorder.on_finish(outcome, summary)?;
        match &mut self.log {
            Some(log) => log.on_finish(outcome, summary),
            None => Ok(()),
        }
    }
}

struct Running {
    simulation: Simulation<AnyPath>,
    recorder: Recorder,
    log: Option<LogObserver>,
}

impl Running {
    fn run_until(&mut self, until: f64) -> Result<bool, Error> {
        let mut observer = RunObserver {
            recorder: &mut self.recorder,
            log: self.log.as_mut(),
        };
        Ok(self.simulation.run_until(until, &mut observer)?.is_some())
    }
}

/// One run of an experiment, advanced by `run_until(t)` in chunks (the GIL is released during
/// each) or `run()`; `pathfollow.simulate` drives it with a progress bar. `log` (a path) writes
/// the MCAP log (flushed every simulated second; finished by `result()`); `physics_period` (s)
/// decimates the recorded internal steps (0 records every one).
#[pyclass(module = "pathfollow", name = "Simulation")]
pub struct PySimulation {
    // A mutex because a pyclass must be `Sync` and the log's compressor is only `Send`.
    running: Mutex<Option<Running>>,
    name: &'static str,
    paper: PaperErrors,
    path: AnyPath,
    log_path: Option<PathBuf>,
    duration: f64,
    time_step: f64,
}

fn state_error(message: &str) -> PyErr {
    to_py(Error::Log {
        message: message.to_owned(),
    })
}

impl PySimulation {
    fn with_running<T>(&self, f: impl FnOnce(&mut Running) -> PyResult<T>) -> PyResult<T> {
        let mut guard = self
            .running
            .lock()
            .map_err(|_| state_error("the simulation failed in another thread"))?;
        match guard.as_mut() {
            Some(running) => f(running),
            None => Err(input_error(
                "simulation",
                "the simulation's result was already taken".to_owned(),
            )),
        }
    }
}

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(signature = (experiment, *, log=None, physics_period=0.01))]
    fn new(
        py: Python<'_>,
        experiment: &Bound<'_, PyExperiment>,
        log: Option<PathBuf>,
        physics_period: f64,
    ) -> PyResult<Self> {
        let e = experiment.get();
        let config = e.config.clone();
        let recorder = Recorder::with_sample_period(physics_period).py()?;
        let (simulation, log_observer) = py
            .detach(|| -> Result<_, Error> {
                let simulation = Simulation::new(config.clone())?;
                let log_observer = match &log {
                    Some(path) => Some(LogObserver::create(
                        path,
                        &LoggerOptions::default(),
                        &config,
                        e.name,
                    )?),
                    None => None,
                };
                Ok((simulation, log_observer))
            })
            .py()?;
        Ok(Self {
            running: Mutex::new(Some(Running {
                simulation,
                recorder,
                log: log_observer,
            })),
            name: e.name,
            paper: e.paper,
            path: config.path.clone(),
            log_path: log,
            duration: config.duration,
            time_step: config.time_step,
        })
    }

    /// Runs until the simulated time reaches `until` (s) or the run ends, with the GIL
    /// released. Returns whether the run has ended. A failure (e.g. writing the log) raises
    /// and stops the run.
    fn run_until(&self, py: Python<'_>, until: f64) -> PyResult<bool> {
        self.with_running(|running| py.detach(|| running.run_until(until)).py())
    }

    /// Runs to the end and returns the result.
    fn run(&self, py: Python<'_>) -> PyResult<PySimResult> {
        let end = self.duration + self.time_step;
        self.run_until(py, end)?;
        self.result(py)
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> PyResult<f64> {
        self.with_running(|r| Ok(r.simulation.time()))
    }
    /// Time limit (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.duration
    }
    /// Whether the run has ended.
    #[getter]
    fn done(&self) -> PyResult<bool> {
        self.with_running(|r| Ok(r.simulation.outcome().is_some()))
    }
    /// Arc length (m) of the last measured closest point, and the path's length (m).
    #[getter]
    fn progress(&self) -> PyResult<(f64, f64)> {
        self.with_running(|r| {
            let s = r.simulation.summary();
            Ok((s.arc_length, s.path_length))
        })
    }

    /// The result of the ended run (finishes the log). Can be taken once.
    fn result(&self, py: Python<'_>) -> PyResult<PySimResult> {
        let mut guard = self
            .running
            .lock()
            .map_err(|_| state_error("the simulation failed in another thread"))?;
        let report = match guard.as_ref() {
            Some(r) => r.simulation.report().ok_or_else(|| {
                input_error(
                    "simulation",
                    "the run has not ended: run it to the end (run() or run_until) first"
                        .to_owned(),
                )
            })?,
            None => {
                return Err(input_error(
                    "simulation",
                    "the simulation's result was already taken".to_owned(),
                ));
            }
        };
        let Some(running) = guard.take() else {
            return Err(input_error(
                "simulation",
                "the simulation's result was already taken".to_owned(),
            ));
        };
        if let Some(log) = running.log {
            py.detach(|| log.finish()).py()?;
        }
        PySimResult::new(
            self.name,
            self.paper,
            &self.path,
            running.recorder,
            report.outcome,
            report.summary,
            report.table,
            self.log_path.clone(),
        )
    }
}

/// A finished run: `control` (one row per control step, the columns of the core's recorder:
/// `time` (capture time, s), `measured_x..z`, `true_x..z`, `s, d_y, theta_de, d_z, theta_ie`,
/// `true_d_y, ...`, chained `x1..x5`, `u1..u3`, `omega_y`, `omega_z`, `field_x..z`, `status`,
/// ...; NaN where undefined) and `physics` (internal steps: `time`, centre of mass `x, y, z`,
/// `axis_*`, fields, `current_*`, `voltage_*`, `saturated_*`) as dicts of numpy arrays, the
/// `outcome`, the counters (`summary`), `reference` (points of the path), `log` (the MCAP file
/// or `None`) and `table()` (Table I numbers, measured and true).
#[pyclass(frozen, module = "pathfollow", name = "SimResult")]
pub struct PySimResult {
    name: &'static str,
    paper: PaperErrors,
    /// The run's columns until they are turned into numpy arrays (empty in an unpickled result,
    /// whose arrays are given).
    recorder: Recorder,
    reference: Vec<Vector3>,
    /// `outcome_name` of the outcome, whether it completed, and its text (kept as data: an
    /// outcome's error is not rebuilt from a pickle).
    outcome: &'static str,
    completed: bool,
    outcome_text: String,
    summary: Summary,
    table: ErrorTable,
    log: Option<PathBuf>,
    control: PyOnceLock<Py<PyDict>>,
    physics: PyOnceLock<Py<PyDict>>,
}

impl PySimResult {
    #[allow(clippy::too_many_arguments)]
    fn new(
        name: &'static str,
        paper: PaperErrors,
        path: &AnyPath,
        recorder: Recorder,
        outcome: Outcome,
        summary: Summary,
        table: ErrorTable,
        log: Option<PathBuf>,
    ) -> PyResult<Self> {
        Ok(Self {
            name,
            paper,
            reference: reference_points(path).py()?,
            recorder,
            outcome: outcome_name(&outcome),
            completed: outcome.completed(),
            outcome_text: outcome_text(&outcome, &summary),
            summary,
            table,
            log,
            control: PyOnceLock::new(),
            physics: PyOnceLock::new(),
        })
    }
}

/// The outcome in words, with its details.
fn outcome_text(outcome: &Outcome, s: &Summary) -> String {
    match outcome {
        Outcome::Completed => "followed the path to its end".to_owned(),
        Outcome::TimeLimit => format!(
            "time limit reached at s = {:.1} mm of {:.1} mm",
            s.arc_length * 1e3,
            s.path_length * 1e3
        ),
        Outcome::Lost { error } => format!(
            "lost at s = {:.1} mm of {:.1} mm: {error}",
            s.arc_length * 1e3,
            s.path_length * 1e3
        ),
        Outcome::LeftWorkspace { position } => format!(
            "left the beaker at ({:.1}, {:.1}, {:.1}) mm",
            position.x * 1e3,
            position.y * 1e3,
            position.z * 1e3
        ),
    }
}

/// The names `outcome_name` gives, for an unpickled result.
const OUTCOME_NAMES: [&str; 4] = ["completed", "time_limit", "lost", "left_workspace"];

type CoreStatistics = (u64, [(f64, f64, f64, f64); 4]);

fn statistics_from_tuple((samples, rows): CoreStatistics) -> ErrorStatistics {
    let s = |(rms, sd, mean, max_abs): (f64, f64, f64, f64)| pathfollow_core::sim::Statistic {
        rms,
        sd,
        mean,
        max_abs,
    };
    ErrorStatistics {
        samples,
        d_y: s(rows[0]),
        d_z: s(rows[1]),
        theta_de: s(rows[2]),
        theta_ie: s(rows[3]),
    }
}

fn summary_from_dict(d: &Bound<'_, PyDict>) -> PyResult<Summary> {
    let get = |name: &str| -> PyResult<Bound<'_, PyAny>> {
        d.get_item(name)?
            .ok_or_else(|| input_error("summary", format!("a pickled summary lacks {name:?}")))
    };
    Ok(Summary {
        time: get("time")?.extract()?,
        steps: get("steps")?.extract()?,
        control_steps: get("control_steps")?.extract()?,
        failures: get("failures")?.extract()?,
        turn_rate_limited: get("turn_rate_limited")?.extract()?,
        recovering: get("recovering")?.extract()?,
        saturated_steps: get("saturated_steps")?.extract()?,
        arc_length: get("arc_length")?.extract()?,
        path_length: get("path_length")?.extract()?,
    })
}

/// The columns as numpy arrays, named as everywhere (`pathfollow.names`: `status` as names).
fn columns_dict<'py>(
    py: Python<'py>,
    columns: &pathfollow_core::sim::Columns,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, values) in columns.iter() {
        d.set_item(name, PyArray1::from_slice(py, values))?;
    }
    Ok(py
        .import("pathfollow.names")?
        .getattr("_sim_columns")?
        .call1((d,))?
        .cast_into::<PyDict>()?)
}

fn statistics_tuple(s: &ErrorStatistics) -> (u64, [(f64, f64, f64, f64); 4]) {
    let t = |x: &pathfollow_core::sim::Statistic| (x.rms, x.sd, x.mean, x.max_abs);
    (
        s.samples,
        [t(&s.d_y), t(&s.d_z), t(&s.theta_de), t(&s.theta_ie)],
    )
}

fn outcome_name(outcome: &Outcome) -> &'static str {
    match outcome {
        Outcome::Completed => "completed",
        Outcome::TimeLimit => "time_limit",
        Outcome::Lost { .. } => "lost",
        Outcome::LeftWorkspace { .. } => "left_workspace",
    }
}

#[pymethods]
impl PySimResult {
    /// The experiment's name.
    #[getter]
    fn name(&self) -> &'static str {
        self.name
    }
    /// How the run ended: `"completed"` (past the end of the path), `"time_limit"`, `"lost"`
    /// (too many failed control steps in a row) or `"left_workspace"`.
    #[getter]
    fn outcome(&self) -> &'static str {
        self.outcome
    }
    /// Whether the swimmer followed the path to its end.
    #[getter]
    fn completed(&self) -> bool {
        self.completed
    }
    /// The outcome in words, with its details.
    fn outcome_text(&self) -> String {
        self.outcome_text.clone()
    }
    /// Counters: `time` (s simulated), `steps`, `control_steps`, `failures`,
    /// `turn_rate_limited`, `recovering`, `saturated_steps`, `arc_length` and `path_length`
    /// (m).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.summary;
        let d = PyDict::new(py);
        d.set_item("time", s.time)?;
        d.set_item("steps", s.steps)?;
        d.set_item("control_steps", s.control_steps)?;
        d.set_item("failures", s.failures)?;
        d.set_item("turn_rate_limited", s.turn_rate_limited)?;
        d.set_item("recovering", s.recovering)?;
        d.set_item("saturated_steps", s.saturated_steps)?;
        d.set_item("arc_length", s.arc_length)?;
        d.set_item("path_length", s.path_length)?;
        Ok(d)
    }
    /// One row per control step: a dict of float64 arrays (made on first access).
    #[getter]
    fn control<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = self.control.get_or_try_init(py, || {
            columns_dict(py, &self.recorder.control).map(Bound::unbind)
        })?;
        Ok(d.bind(py).clone())
    }
    /// One row per recorded internal step: a dict of float64 arrays (made on first access);
    /// with an N-coil rig also `channel_currents` (A), shape (rows, channels).
    #[getter]
    fn physics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = self.physics.get_or_try_init(py, || {
            let d = columns_dict(py, &self.recorder.physics)?;
            let r = &self.recorder;
            if r.channel_count > 0 {
                // An N-coil rig's currents (A), one row per physics row.
                let rows: Vec<Vec<f64>> = r
                    .channel_currents
                    .chunks(r.channel_count)
                    .map(<[f64]>::to_vec)
                    .collect();
                d.set_item("channel_currents", PyArray2::from_vec2(py, &rows)?)?;
            }
            Ok::<_, PyErr>(d.unbind())
        })?;
        Ok(d.bind(py).clone())
    }
    /// Points of the reference path (m), shape (M, 3), every 0.25 mm of arc length.
    #[getter]
    fn reference<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array_n3(py, &self.reference)
    }
    /// The MCAP log written, or `None`.
    #[getter]
    fn log(&self) -> Option<PathBuf> {
        self.log.clone()
    }
    /// The paper's Table I row: `(rms, sd)`, each `(d_y (µm), d_z (µm), theta_de (rad),
    /// theta_ie (rad))`.
    #[getter]
    fn paper(&self) -> ([f64; 4], [f64; 4]) {
        (self.paper.rms, self.paper.sd)
    }
    /// The error table (a `pathfollow.table.ErrorTable`): RMS and SD of `d_y`, `d_z` (µm) and
    /// `theta_de`, `theta_ie` (rad), as measured and true, with the paper's row and the count
    /// of steps; `print` it to see it like Table I.
    fn table<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("pathfollow.table")?
            .getattr("_from_core")?
            .call1((
                self.name,
                statistics_tuple(&self.table.measured),
                statistics_tuple(&self.table.truth),
                self.control(py)?,
            ))
    }

    /// Equal when every column (NaN where NaN), counter, statistic and the outcome are.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let py = other.py();
        let Ok(o) = other.cast::<PySimResult>() else {
            return Ok(py.NotImplemented());
        };
        let o = o.get();
        let mut equal = self.name == o.name
            && self.outcome == o.outcome
            && self.completed == o.completed
            && self.outcome_text == o.outcome_text
            && self.summary == o.summary
            && self.table == o.table
            && self.reference == o.reference
            && self.log == o.log;
        if equal {
            let same = py.import("pathfollow.names")?.getattr("_columns_equal")?;
            equal = same
                .call1((self.control(py)?, o.control(py)?))?
                .is_truthy()?
                && same
                    .call1((self.physics(py)?, o.physics(py)?))?
                    .is_truthy()?;
        }
        Ok(equal.into_pyobject(py)?.to_owned().into_any().unbind())
    }

    /// Pickling: the arrays, counters and statistics, rebuilt by `_restore`.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let r = slf.get();
        let args = (
            r.name,
            r.outcome,
            r.completed,
            &r.outcome_text,
            r.summary(py)?,
            (
                statistics_tuple(&r.table.measured),
                statistics_tuple(&r.table.truth),
            ),
            r.reference(py)?,
            r.log.clone(),
            r.control(py)?,
            r.physics(py)?,
        )
            .into_pyobject(py)?;
        Ok((slf.get_type().getattr("_restore")?, args))
    }

    /// The result `__reduce__` describes (for pickle only).
    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    fn _restore(
        py: Python<'_>,
        name: &str,
        outcome: &str,
        completed: bool,
        outcome_text: String,
        summary: &Bound<'_, PyDict>,
        table: (CoreStatistics, CoreStatistics),
        reference: &Bound<'_, PyAny>,
        log: Option<PathBuf>,
        control: Bound<'_, PyDict>,
        physics: Bound<'_, PyDict>,
    ) -> PyResult<Self> {
        let (name, paper) = preset_identity(name)?;
        let outcome = OUTCOME_NAMES
            .iter()
            .find(|n| **n == outcome)
            .ok_or_else(|| input_error("outcome", format!("unknown outcome {outcome:?}")))?;
        let result = Self {
            name,
            paper,
            recorder: Recorder::new(),
            reference: crate::convert::points(reference, "reference")?,
            outcome,
            completed,
            outcome_text,
            summary: summary_from_dict(summary)?,
            table: ErrorTable {
                measured: statistics_from_tuple(table.0),
                truth: statistics_from_tuple(table.1),
            },
            log,
            control: PyOnceLock::new(),
            physics: PyOnceLock::new(),
        };
        let _ = result.control.set(py, control.unbind());
        let _ = result.physics.set(py, physics.unbind());
        Ok(result)
    }

    fn __repr__(&self) -> String {
        format!(
            "SimResult({:?}, outcome={:?}, time={:.2}, control_steps={})",
            self.name, self.outcome, self.summary.time, self.summary.control_steps
        )
    }
}

/// Runs every experiment of `experiments` to its end in parallel (rayon, `threads` workers,
/// default and at most one per core: more cannot run at once, and each run is the same on any
/// number of workers), the GIL released, and returns their `SimResult`s in order. Each run is
/// the same as `Simulation(e).run()` (no log). The first failure raises; `threads` above 1024
/// is refused as a typo (`InputError`).
#[pyfunction]
#[pyo3(signature = (experiments, *, threads=None, physics_period=0.01))]
pub fn simulate_many(
    py: Python<'_>,
    experiments: &Bound<'_, PyAny>,
    threads: Option<Threads>,
    physics_period: f64,
) -> PyResult<Py<PyList>> {
    let threads = threads.map(|Threads(n)| n);
    let experiments: Vec<PyExperiment> = experiments
        .try_iter()?
        .map(|e| e.and_then(|e| Ok(e.cast::<PyExperiment>()?.get().clone())))
        .collect::<PyResult<_>>()?;
    Recorder::with_sample_period(physics_period).py()?;
    if threads == Some(0) {
        return Err(input_error(
            "threads",
            "threads must be at least 1 (or None: one per core)".to_owned(),
        ));
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    // Lossless: at most 1024 (`Threads`).
    let threads = threads.map(|n| (n as usize).min(cores));
    let run = |e: &PyExperiment| -> Result<(Recorder, pathfollow_core::sim::Report), Error> {
        let mut recorder = Recorder::with_sample_period(physics_period)?;
        let report = Simulation::new(e.config.clone())?.run(&mut recorder)?;
        Ok((recorder, report))
    };
    // A pool of this call's own, never rayon's global one: the global pool's threads do not
    // survive a fork, so a forked child (a `fork` process pool after a run in the parent) that
    // used it would wait for ever. Starting two threads costs ~0.1 ms, against ~60 ms a run.
    let threads = threads.unwrap_or(cores);
    let runs = py.detach(|| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map(|pool| pool.install(|| experiments.par_iter().map(run).collect::<Vec<_>>()))
            .map_err(|e| e.to_string())
    });
    let runs = runs.map_err(pyo3::exceptions::PyRuntimeError::new_err)?;
    let results = PyList::empty(py);
    for (e, run) in experiments.iter().zip(runs) {
        let (recorder, report) = run.py()?;
        let result = PySimResult::new(
            e.name,
            e.paper,
            &e.config.path,
            recorder,
            report.outcome,
            report.summary,
            report.table,
            None,
        )?;
        results.append(Py::new(py, result)?)?;
    }
    Ok(results.unbind())
}

/// `Experiment.replace(coils=...)`: a `CoilSystem` (the three pairs, or a rig of circular
/// windings such as `CoilSystem.eight_coil()`) or its name, `"helmholtz"` (the preset's
/// pairs) or `"eight_coil"`. Returns the pairs to set (if any) and the rig to drive.
fn coil_choice(value: &Bound<'_, PyAny>) -> PyResult<(Option<CoilSystem>, Option<CoilRig>)> {
    if let Ok(name) = value.extract::<String>() {
        return match name.as_str() {
            "helmholtz" => Ok((None, None)),
            "eight_coil" => Ok((None, Some(CoilRig::eight_coil()))),
            other => Err(input_error(
                "coils",
                format!(
                    "unknown coils '{other}': expected 'helmholtz', 'eight_coil' or a CoilSystem"
                ),
            )),
        };
    }
    let Ok(system) = value.cast::<PyCoilSystem>() else {
        return Err(input_error(
            "coils",
            "coils must be a CoilSystem, 'helmholtz' or 'eight_coil'".to_owned(),
        ));
    };
    let system = system.get();
    match &system.1 {
        None => Ok((Some(system.0), None)),
        Some(RigModel::Windings(rig)) => Ok((None, Some(*rig))),
        Some(RigModel::Multipole(..)) => Err(input_error(
            "coils",
            "the simulator drives circular windings (CoilSystem.eight_coil() or the pairs); an \
             MPEM calibration (from_mpem) is not simulated"
                .to_owned(),
        )),
    }
}

/// What `Experiment.__reduce__` pickles of the lab's knowledge: the controller's model, the
/// gravity and lag feedforwards and the observer's prior (a pickle without the prior's flag
/// has it off), and the rig ([`rig_state`]).
type Knowledge<'py> = (
    Option<Bound<'py, PySwimmer>>,
    Vec<bool>,
    Option<(String, Vec<f64>)>,
);

/// A rig for pickling: the preset it is (`"eight_coil"`) and its channels' current limits (A).
fn rig_state(rig: &CoilRig) -> PyResult<(String, Vec<f64>)> {
    let preset = CoilRig::eight_coil();
    if rig.windings() != preset.windings()
        || rig.channels().len() != preset.channels().len()
        || rig.section_nodes != preset.section_nodes
        || rig.gradient_nodes != preset.gradient_nodes
    {
        return Err(input_error(
            "coils",
            "only the eight_coil rig (with any channel limits) can be pickled".to_owned(),
        ));
    }
    Ok((
        "eight_coil".to_owned(),
        rig.channels().iter().map(|c| c.max_current).collect(),
    ))
}

/// The rig [`rig_state`] describes.
fn rig_from_state(name: &str, limits: &[f64]) -> PyResult<CoilRig> {
    if name != "eight_coil" {
        return Err(input_error("coils", format!("unknown rig '{name}'")));
    }
    let mut rig = CoilRig::eight_coil();
    for (k, &limit) in limits.iter().enumerate() {
        rig = rig.with_channel_limit(k, limit).py()?;
    }
    Ok(rig)
}
