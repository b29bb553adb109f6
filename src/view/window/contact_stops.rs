//! "Stop at contact" off the interactive path: a drag step's bisection ([`crate::prevent`]) runs
//! on a thread of its own, so the window keeps drawing and taking input while a step that
//! touches is weighed (nine poses and detections: seconds at 100 k vertices on a CPU rasterizer).
//!
//! One step is weighed at a time, from the pose on screen when it starts; while it runs, the
//! drag's newest pose waits in one slot (a newer one replaces it: the cursor's latest place is
//! what counts), and starts from the answer once that is on screen. An answer is taken only while
//! the pose it started from is still the one on screen; where something else changed the pose in
//! the meantime (an undo, a panel edit) it is dropped.

use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};
use std::time::Instant;

use crate::error::Error;
use crate::gpu::GpuContext;
use crate::prevent::{Prevented, Preventer};
use crate::rig::Rig;
use crate::scene::BoundScene;

/// A step to weigh: from the pose on screen (edit generation `generation`) towards `to`.
struct Step {
    from: Rig,
    to: Rig,
    generation: u64,
}

/// A weighed step.
pub(super) struct Answer {
    /// The edit generation the step started from.
    pub generation: u64,
    /// The pose asked for (taken as it is where the step could not be weighed).
    pub to: Rig,
    /// Where the step stopped, or why it could not be weighed.
    pub stopped: Result<(Rig, Prevented), Error>,
    /// What the step cost on its thread, in ms.
    pub ms: f64,
}

/// The thread that weighs drag steps, and the step waiting for it.
pub(super) struct ContactStops {
    steps: Sender<Step>,
    answers: Receiver<Answer>,
    in_flight: bool,
    waiting: Option<Rig>,
}

impl ContactStops {
    /// Starts the thread. Its clean test is built there, on `ctx` (where the GPU's face pass
    /// does not fit, the CPU reference), before the first step: the window does not wait for it.
    pub(super) fn start(ctx: GpuContext, scene: Arc<BoundScene>, triangles: Arc<Vec<[u32; 3]>>) -> Self {
        let (steps, step_rx) = channel::<Step>();
        let (answer_tx, answers) = channel();
        std::thread::spawn(move || {
            // The scene's faces were checked when it loaded, so the CPU's test is there; were it
            // not, every step answers why.
            let mut preventer =
                Preventer::gpu(&ctx, &scene, &triangles).or_else(|_| Preventer::cpu(&scene, &triangles));
            // Ends when the viewer drops its side.
            while let Ok(step) = step_rx.recv() {
                let clock = Instant::now();
                let stopped = match &mut preventer {
                    Ok(p) => p.stop_at_contact(&scene, &step.from, &step.to),
                    Err(e) => Err(crate::Error::Invalid { place: "prevention".into(), message: e.to_string() }),
                };
                let ms = clock.elapsed().as_secs_f64() * 1e3;
                let answer = Answer { generation: step.generation, to: step.to, stopped, ms };
                if answer_tx.send(answer).is_err() {
                    break;
                }
            }
        });
        Self { steps, answers, in_flight: false, waiting: None }
    }

    /// Asks for the step from `from` (the pose on screen, edit generation `generation`) to `to`:
    /// weighed now if the thread is free, else kept as the next step (replacing one kept before).
    pub(super) fn ask(&mut self, from: &Rig, to: Rig, generation: u64) {
        if self.in_flight {
            self.waiting = Some(to);
            return;
        }
        self.in_flight = self.steps.send(Step { from: from.clone(), to, generation }).is_ok();
    }

    /// The answer to the step in flight, once it is in (without waiting).
    pub(super) fn answer(&mut self) -> Option<Answer> {
        match self.answers.try_recv() {
            Ok(a) => {
                self.in_flight = false;
                Some(a)
            }
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => {
                self.in_flight = false;
                None
            }
        }
    }

    /// The step kept while another was weighed, now that the thread is free.
    pub(super) fn take_waiting(&mut self) -> Option<Rig> {
        if self.in_flight { None } else { self.waiting.take() }
    }

    /// Whether a step is being weighed or waits to be.
    pub(super) fn busy(&self) -> bool {
        self.in_flight || self.waiting.is_some()
    }
}
