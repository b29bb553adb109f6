//! [`Deformer`]: one bound scene posed again and again on one backend — the GPU engine with the
//! scene's bindings and faces uploaded once, or the f64 CPU reference — with the last pose's
//! positions, normals and detection read on request.
//!
//! It is the one posing path above the stages: the commands' [`super::pose_on`], the
//! Python module and an application that wants positions back (not buffers to draw from) all
//! go through it. Under [`Backend::Auto`] a GPU that fails (validation, out of memory, a lost
//! device) or a job that does not fit the adapter is noted and the CPU reference redoes the
//! pose, as [`super::run_with_fallback`] does for whole jobs; every other error is the
//! answer on every backend.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Instant;

use glam::DVec3;

use super::Backend;
use crate::detect::{Detection, Detector};
use crate::error::Error;
use crate::frames::FrameTable;
use crate::gpu::{GpuContext, GpuEngine};
use crate::pose::hierarchy;
use crate::rig::Rig;
use crate::scene::BoundScene;

/// A bound scene and its mesh's faces on one backend, posed again and again.
///
/// ```no_run
/// # fn main() -> Result<(), axdeform::Error> {
/// use std::sync::Arc;
/// use axdeform::{Backend, BoundScene, Deformer, mesh, rig};
/// let mesh = mesh::read_mesh("examples/rod/rod.obj".as_ref())?;
/// let rig = rig::load_rig("examples/rod/twist.json".as_ref())?;
/// let scene = Arc::new(BoundScene::bind(rig, mesh.positions.clone())?);
/// let mut deformer = Deformer::new(Backend::Auto, None, scene.clone(), mesh.triangles.into())?;
/// deformer.pose(&scene.rig)?;
/// let posed: Vec<glam::DVec3> = deformer.positions()?;
/// # Ok(()) }
/// ```
pub struct Deformer {
    scene: Arc<BoundScene>,
    triangles: Arc<[[u32; 3]]>,
    backend: Backend,
    gpu: Option<Gpu>,
    /// The fast CPU backend's layout of the scene (`crate::fast`), where it poses.
    fast: Option<Box<crate::fast::FastDeformer>>,
    /// Detection: off until asked for ([`Deformer::set_detection`] or [`Deformer::detect`]).
    detector: Option<Arc<Detector>>,
    last: Option<Last>,
    notes: Vec<String>,
    timings: BTreeMap<String, f64>,
}

/// The GPU side: the engine with the scene uploaded, and what it could take.
struct Gpu {
    ctx: GpuContext,
    engine: GpuEngine,
    /// Normals on the GPU (the mesh fits one storage binding); else from the read positions.
    normals: bool,
    /// `None` until detection is prepared; then whether it runs whole on the GPU (else its
    /// face passes are finished on the CPU, [`Detector::finish`]).
    detection_whole: Option<bool>,
}

/// The last pose.
struct Last {
    /// The rig it posed.
    rig: Rig,
    /// Its LCF tables (the CPU reference builds them; on the GPU only detection needs them).
    tables: Option<Vec<FrameTable>>,
    /// The CPU reference's positions (`None` on the GPU: they stay in its buffers).
    positions: Option<Vec<DVec3>>,
    /// The CPU's fold measures of that pose, where detection was on.
    measures: Option<Vec<f64>>,
    /// Whether the GPU's deform pass wrote the fold bits detection reads.
    fold_bits: bool,
    /// Whether some curve slides or keeps its length in this pose: vertices sit off the curve
    /// segments they were bound to, which the GPU's per-vertex detection groups them by, so
    /// detection runs on the CPU ([`BoundScene::detect_cpu`]).
    along: bool,
    /// The fast CPU backend's positions and fold measures (f32).
    fast: Option<crate::fast::FastPose>,
}

impl Last {
    /// Whether the pose is in host memory (the CPU reference's or the fast backend's).
    fn on_host(&self) -> bool {
        self.positions.is_some() || self.fast.is_some()
    }
}

impl Deformer {
    /// Binds nothing (the scene is bound): uploads the scene's bindings and faces to the GPU
    /// when `ctx` is given, or prepares the CPU reference. Under [`Backend::Auto`] a GPU that
    /// cannot take the scene leaves the CPU reference, said in [`Deformer::notes`];
    /// under [`Backend::Gpu`] that is the error. With [`Backend::Cpu`], `ctx` is ignored.
    pub fn new(
        backend: Backend,
        ctx: Option<&GpuContext>,
        scene: Arc<BoundScene>,
        triangles: Arc<[[u32; 3]]>,
    ) -> Result<Self, Error> {
        crate::mesh::check_faces(scene.rest_positions.len(), &triangles)?;
        let mut d = Self {
            scene,
            triangles,
            backend,
            gpu: None,
            fast: None,
            detector: None,
            last: None,
            notes: Vec::new(),
            timings: BTreeMap::new(),
        };
        let clock = Instant::now();
        if let (Some(ctx), Backend::Gpu | Backend::Auto) = (ctx, backend) {
            match d.upload(ctx) {
                Ok(gpu) => d.gpu = Some(gpu),
                Err(e) => d.fall_back(e)?,
            }
        } else if backend == Backend::Gpu {
            return Err(Error::NoAdapter("Deformer::new: the GPU backend was asked for without a GPU context".into()));
        }
        if d.gpu.is_none() && matches!(backend, Backend::CpuFast | Backend::Auto) {
            d.fast = Some(Box::new(crate::fast::FastDeformer::new(&d.scene, &d.triangles)?));
        }
        time(&mut d.timings, "upload", clock);
        Ok(d)
    }

    fn upload(&mut self, ctx: &GpuContext) -> Result<Gpu, Error> {
        let mut engine = GpuEngine::new(ctx, &self.scene)?;
        // Normals on the GPU where the mesh fits one storage binding (else from the positions).
        let normals = match engine.set_faces(&self.triangles) {
            Ok(()) => true,
            Err(e @ Error::Unsupported { .. }) => {
                self.notes.push(e.to_string());
                false
            }
            Err(e) => return Err(e),
        };
        super::fault_point(ctx);
        Ok(Gpu { ctx: ctx.clone(), engine, normals, detection_whole: None })
    }

    /// Under [`Backend::Auto`], a GPU failure or a job the adapter cannot take is noted and
    /// the GPU dropped (the fast CPU backend answers from now on); otherwise it is the error.
    fn fall_back(&mut self, e: Error) -> Result<(), Error> {
        let recoverable = e.is_gpu_failure() || matches!(e, Error::Unsupported { .. });
        if !(recoverable && self.backend == Backend::Auto) {
            return Err(e);
        }
        let why = if matches!(e, Error::Unsupported { .. }) { "the job does not fit the GPU" } else { "GPU failed" };
        self.notes.push(format!("backend auto: {why} ({e}); using the fast CPU backend (cpu-fast)"));
        self.gpu = None;
        if self.fast.is_none() {
            self.fast = Some(Box::new(crate::fast::FastDeformer::new(&self.scene, &self.triangles)?));
        }
        Ok(())
    }

    /// `gpu`, `cpu-fast` or `cpu`: the path that poses now.
    #[must_use]
    pub fn backend_name(&self) -> &'static str {
        match (&self.gpu, &self.fast) {
            (Some(_), _) => "gpu",
            (None, Some(_)) => "cpu-fast",
            (None, None) => "cpu",
        }
    }

    /// The GPU adapter's name (`None` on the CPU reference).
    #[must_use]
    pub fn adapter(&self) -> Option<String> {
        self.gpu.as_ref().map(|g| g.ctx.adapter_name())
    }

    /// The scene posed.
    #[must_use]
    pub fn scene(&self) -> &Arc<BoundScene> {
        &self.scene
    }

    /// What happened that a user should hear of (a fallback, normals left to the CPU), in order.
    #[must_use]
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// Milliseconds per stage of the calls so far (`upload`, `frames`, `deform`, `normals`,
    /// `detect`, `readback`; the report's `timings_ms`), each the last call's.
    #[must_use]
    pub fn timings(&self) -> &BTreeMap<String, f64> {
        &self.timings
    }

    /// Turns detection on for the following poses with `detector` (the scene's own settings:
    /// [`Detector::of_scene`]): the GPU's deform pass then writes the fold bits as it goes and
    /// the CPU measures folds from the same LCF evaluation, so [`Deformer::detect`] reads them
    /// without posing again.
    pub fn set_detection(&mut self, detector: Arc<Detector>) {
        if let Some(g) = &mut self.gpu {
            g.engine.set_detection(true, &self.scene.rig);
        }
        self.detector = Some(detector);
    }

    /// Poses the scene with `rig` (the scene's own rig, another with the same curves, or one at
    /// an animation time, [`Rig::at_time`]): handles and hierarchy solved on the CPU, then the
    /// frames and the deformation on the backend. Nothing is read back.
    pub fn pose(&mut self, rig: &Rig) -> Result<(), Error> {
        if self.gpu.is_some() {
            match self.pose_gpu(rig) {
                Ok(()) => return Ok(()),
                Err(e) => self.fall_back(e)?,
            }
        }
        self.pose_host(rig)
    }

    /// The pose on the host: the fast backend where it poses, else the reference.
    fn pose_host(&mut self, rig: &Rig) -> Result<(), Error> {
        if self.fast.is_some() { self.pose_fast(rig) } else { self.pose_cpu(rig) }
    }

    fn pose_fast(&mut self, rig: &Rig) -> Result<(), Error> {
        let clock = Instant::now();
        let (_, tables) = self.scene.pose(rig)?;
        time(&mut self.timings, "frames", clock);
        let clock = Instant::now();
        let criterion = self.detector.as_ref().map(|d| d.settings.local_criterion);
        let fast = self.fast.as_ref().expect("posing on the fast backend");
        // The last pose's buffers are written again (no allocation, no page faults a pose).
        let mut pose = self.last.take().and_then(|l| l.fast).unwrap_or_default();
        fast.pose_into(&self.scene, &tables, criterion, &mut pose);
        time(&mut self.timings, "deform", clock);
        if let Some(vertex) = pose.positions.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(Error::NonFinite { backend: "cpu-fast".into(), vertex });
        }
        let along = BoundScene::moves_along(&tables);
        self.last = Some(Last {
            rig: rig.clone(),
            tables: Some(tables),
            positions: None,
            measures: None,
            fold_bits: false,
            along,
            fast: Some(pose),
        });
        Ok(())
    }

    fn pose_gpu(&mut self, rig: &Rig) -> Result<(), Error> {
        let clock = Instant::now();
        let posed = hierarchy::resolve(rig, &self.scene.rest_tables)?;
        let g = self.gpu.as_mut().expect("posing on the GPU");
        let ctx = g.ctx.clone();
        ctx.checked("frames", || {
            g.engine.upload_pose(&posed)?;
            g.engine.run(|e| g.engine.encode_frames(e))
        })?;
        time(&mut self.timings, "frames", clock);
        let clock = Instant::now();
        g.ctx.checked("deform", || g.engine.run(|e| g.engine.encode_deform(e)))?;
        time(&mut self.timings, "deform", clock);
        let fold_bits = self.detector.is_some();
        let along = posed.iter().any(|c| c.along.moves());
        self.last = Some(Last {
            rig: rig.clone(),
            tables: None,
            positions: None,
            measures: None,
            fold_bits,
            along,
            fast: None,
        });
        Ok(())
    }

    fn pose_cpu(&mut self, rig: &Rig) -> Result<(), Error> {
        let clock = Instant::now();
        let (_, tables) = self.scene.pose(rig)?;
        time(&mut self.timings, "frames", clock);
        let clock = Instant::now();
        let s = &self.scene;
        // With detection the fold measure comes from the same LCF evaluation, as on the GPU.
        let (positions, measures) = match &self.detector {
            Some(d) => {
                let (p, m) = s.deform_cpu_measuring(&tables, d.settings.local_criterion);
                (p, Some(m))
            }
            None => (s.deform_cpu(&tables), None),
        };
        time(&mut self.timings, "deform", clock);
        if let Some(vertex) = positions.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite { backend: "cpu".into(), vertex });
        }
        let along = BoundScene::moves_along(&tables);
        self.last = Some(Last {
            rig: rig.clone(),
            tables: Some(tables),
            positions: Some(positions),
            measures,
            fold_bits: false,
            along,
            fast: None,
        });
        Ok(())
    }

    /// The last pose, or why there is none.
    fn last(&self, call: &str) -> Result<&Last, Error> {
        self.last.as_ref().ok_or_else(|| Error::Usage {
            place: format!("Deformer::{call}"),
            message: "nothing posed yet: call pose first".into(),
        })
    }

    /// Runs `read` on the GPU where the last pose is there; a failure under `auto` poses the
    /// last rig again on the CPU reference and returns `None` (the caller reads the CPU's).
    fn gpu_read<T>(&mut self, read: impl FnOnce(&Gpu) -> Result<T, Error>) -> Result<Option<T>, Error> {
        let Some(g) = &self.gpu else { return Ok(None) };
        if self.last.as_ref().is_some_and(Last::on_host) {
            return Ok(None);
        }
        match read(g) {
            Ok(v) => Ok(Some(v)),
            Err(e) => {
                self.fall_back(e)?;
                let rig = self.last("read")?.rig.clone();
                self.pose_host(&rig)?;
                Ok(None)
            }
        }
    }

    /// The last pose's positions written into `out` (one a vertex, mesh order, f32): from the
    /// GPU the mapped read-back is copied once, straight into `out`.
    pub fn read_positions_into(&mut self, out: &mut [[f32; 3]]) -> Result<(), Error> {
        self.last("read_positions_into")?;
        let n = self.scene.rest_positions.len();
        if out.len() != n {
            return Err(Error::Invalid {
                place: "Deformer::read_positions_into".into(),
                message: format!("room for {} vertices given; the scene has {n}", out.len()),
            });
        }
        let clock = Instant::now();
        let read = self.gpu_read(|g| g.engine.read_positions_into(out))?;
        if read.is_none() {
            let l = self.last.as_ref().expect("posed");
            match (&l.fast, &l.positions) {
                (Some(fast), _) => out.copy_from_slice(&fast.positions),
                (None, Some(cpu)) => {
                    for (o, p) in out.iter_mut().zip(cpu) {
                        *o = p.as_vec3().to_array();
                    }
                }
                (None, None) => unreachable!("a pose on the host has positions"),
            }
        }
        time(&mut self.timings, "readback", clock);
        Ok(())
    }

    /// The last pose's positions (mesh order): the CPU reference's f64 values, or the GPU's f32
    /// values widened.
    pub fn positions(&mut self) -> Result<Vec<DVec3>, Error> {
        self.last("positions")?;
        let clock = Instant::now();
        let n = self.scene.rest_positions.len();
        let read = self.gpu_read(|g| {
            let mut out = vec![[0f32; 3]; n];
            g.engine.read_positions_into(&mut out)?;
            Ok(out)
        })?;
        let positions = match read {
            Some(p) => widen(&p),
            None => self.host_positions(),
        };
        time(&mut self.timings, "readback", clock);
        Ok(positions)
    }

    /// The last pose's area-weighted vertex normals (unit, mesh order): the GPU's normals pass
    /// where the mesh fits it, else `Mesh::vertex_normals` of the positions.
    pub fn normals(&mut self) -> Result<Vec<DVec3>, Error> {
        self.last("normals")?;
        let clock = Instant::now();
        let n = self.scene.rest_positions.len();
        let read = self.gpu_read(|g| {
            if !g.normals {
                return Ok(None);
            }
            g.ctx.checked("normals", || g.engine.run(|e| g.engine.encode_normals(e)))?;
            let mut out = vec![[0f32; 3]; n];
            g.engine.read_normals_into(&mut out)?;
            Ok(Some(widen(&out)))
        })?;
        let fast = self.last.as_ref().and_then(|l| l.fast.as_ref()).zip(self.fast.as_ref());
        let normals = match (read.flatten(), fast) {
            (Some(n), _) => n,
            (None, Some((pose, fast))) => widen(&fast.normals(&pose.positions)),
            (None, None) => {
                crate::mesh::Mesh { positions: self.positions()?, triangles: self.triangles.to_vec() }.vertex_normals()
            }
        };
        time(&mut self.timings, "normals", clock);
        Ok(normals)
    }

    /// Detection on the last pose (the scene's rig's `detect` settings; new versus rest), on the
    /// backend that posed it: the CPU reference's [`Detector::detect_cpu`], or the GPU's passes
    /// whole (finished on the CPU where its face passes do not fit the adapter).
    pub fn detect(&mut self) -> Result<Detection, Error> {
        self.last("detect")?;
        if self.detector.is_none() {
            let clock = Instant::now();
            self.set_detection(Arc::new(Detector::of_scene(&self.scene, &self.triangles)?));
            time(&mut self.timings, "detect_prepare", clock);
        }
        let detector = Arc::clone(self.detector.as_ref().expect("set above"));
        // The GPU's deform pass writes the fold bits only with detection on: a pose made
        // before it was is deformed again.
        let scene = Arc::clone(&self.scene);
        let (rig, fold_bits, along) = {
            let l = self.last("detect")?;
            (l.rig.clone(), l.fold_bits, l.along)
        };
        let tables = match self.last.as_ref().and_then(|l| l.tables.clone()) {
            Some(t) => t,
            None => scene.pose(&rig)?.1,
        };
        let clock = Instant::now();
        if along && self.gpu.is_some() && self.last.as_ref().is_some_and(|l| !l.on_host()) {
            // The GPU's per-vertex passes find vertices by the segments they were bound to;
            // a pose that slides them along is judged on the CPU, on the GPU's positions.
            let positions = self.positions()?;
            let found = scene.detect_cpu(&detector, &tables, &positions, None);
            if !self.notes.iter().any(|n| n.starts_with("detection: slide")) {
                self.notes.push(
                    "detection: slide or keep length moves vertices off their bound segments; detection ran on the CPU"
                        .into(),
                );
            }
            time(&mut self.timings, "detect", clock);
            return Ok(found);
        }
        let mut prepare_note = None;
        let on_gpu = self.gpu_read(|g| {
            if !fold_bits {
                g.ctx.checked("deform", || g.engine.run(|e| g.engine.encode_deform(e)))?;
            }
            Ok(())
        })?;
        let found = if on_gpu.is_some() {
            let g = self.gpu.as_mut().expect("on the GPU");
            let whole = match g.detection_whole {
                Some(w) => w,
                None => {
                    let w = match super::prepare_detection(&mut g.engine, &detector) {
                        Ok(None) => true,
                        Ok(Some(why)) => {
                            prepare_note = Some(why);
                            false
                        }
                        Err(e) => return Err(e),
                    };
                    g.detection_whole = Some(w);
                    w
                }
            };
            let broad = detector.broad_phase(&tables);
            let result = (|| {
                g.engine.upload_detection(&detector.sections, &broad)?;
                g.ctx.checked("detect", || g.engine.run(|e| g.engine.encode_detect(e)))?;
                if whole {
                    g.engine.read_detection_of(&detector)
                } else {
                    let flags = g.engine.read_flags()?;
                    let mut out = vec![[0f32; 3]; scene.rest_positions.len()];
                    g.engine.read_positions_into(&mut out)?;
                    Ok(detector.finish(&flags, &widen(&out)))
                }
            })();
            match result {
                Ok(found) => Some(found),
                Err(e) => {
                    self.fall_back(e)?;
                    self.pose_host(&rig)?;
                    None
                }
            }
        } else {
            None
        };
        if let Some(why) = prepare_note {
            self.notes.push(why);
        }
        let found = match found {
            Some(f) => f,
            None => {
                let positions = self.host_positions();
                let l = self.last.as_ref().expect("posed");
                let tables = l.tables.as_ref().expect("posed on the host");
                let fast_measures: Option<Vec<f64>> = l
                    .fast
                    .as_ref()
                    .and_then(|f| f.measures.as_ref())
                    .map(|m| m.iter().map(|&v| f64::from(v)).collect());
                scene.detect_cpu(&detector, tables, &positions, l.measures.as_deref().or(fast_measures.as_deref()))
            }
        };
        time(&mut self.timings, "detect", clock);
        Ok(found)
    }
}

/// Records a stage's milliseconds since `since`.
fn time(timings: &mut BTreeMap<String, f64>, stage: &str, since: Instant) {
    timings.insert(stage.to_owned(), since.elapsed().as_secs_f64() * 1e3);
}

impl Deformer {
    /// The last pose's positions in host memory (the reference's, or the fast backend's widened).
    fn host_positions(&self) -> Vec<DVec3> {
        let l = self.last.as_ref().expect("posed");
        match (&l.positions, &l.fast) {
            (Some(p), _) => p.clone(),
            (None, Some(f)) => widen(&f.positions),
            (None, None) => unreachable!("a pose on the host has positions"),
        }
    }
}

/// f32 triples widened to f64 vectors.
fn widen(v: &[[f32; 3]]) -> Vec<DVec3> {
    v.iter().map(|p| glam::Vec3::from_array(*p).as_dvec3()).collect()
}
