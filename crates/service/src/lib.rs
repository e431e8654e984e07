//! # scarab-service: the board's request handling
//!
//! The protocol loop: requests in, responses out, plans run one iteration at a
//! time between reads of the serial line. It is portable: the serial line is
//! any `embedded-io` stream, and what only a board has (a clock, a watchdog,
//! its stack paint, its fault hooks) comes through the [`Board`] trait, so the
//! firmware binds it to the mps2 peripherals and a host (a test, a fuzz
//! target, a server) to its own, with one implementation of the requests.
//!
//! Storage ([`Storage`]) is owned by the caller and sized for the `field`
//! scenario class (128 x 128 posts): the active terrain packed at a byte a
//! post ([`scarab_core::packed`], rounded up, the grid's excess raised to
//! match), and one area shared by the upload in progress and the swarm. An
//! upload is checked and packed as its chunks arrive
//! ([`scarab_core::receive`]) and copied over the active terrain only when the
//! whole blob checks out, so a bad upload never costs the active scenario; a
//! plan cannot run during an upload, so the swarm takes the same memory.
//!
//! The pieces: [`Board`] (`board.rs`), the capacities and [`Storage`]
//! (`storage.rs`), the serial line (`line.rs`), the line served while a plan
//! runs (`serving.rs`), and here the requests themselves ([`App`]).

#![cfg_attr(not(feature = "std"), no_std)]
#![deny(unsafe_code)]
#![warn(missing_docs)]

/// Logs through defmt when the `defmt` feature is on, else not at all.
macro_rules! log {
    ($level:ident, $($t:tt)*) => {
        #[cfg(feature = "defmt")]
        defmt::$level!($($t)*);
    };
}

mod board;
mod line;
#[cfg(feature = "std")]
pub mod mem;
mod serving;
mod storage;

use embedded_io::{Read, ReadReady, Write};
use heapless::Vec;
use scarab_core::blob::BlobHeader;
use scarab_core::cost::AnyCost;
use scarab_core::optim::dbo::DboParams;
use scarab_core::optim::{Budget, OptimError, Run, StopReason};
use scarab_core::packed::Packed;
use scarab_core::problem::{PathProblem, Problem};
use scarab_core::receive;
use scarab_core::replan;
use scarab_core::scenario::{MAX_FREE_WAYPOINTS, Params, Point, Scenario, ScenarioError};
use scarab_core::terrain::Terrain;
use scarab_core::threat::Threat;
use scarab_proto::frame::Deframer;
use scarab_proto::message::{
    Algorithm, BootReason, EVENT_SEQ, Ended, ErrorCode, PROTOCOL_VERSION, PlanReply, PlanRequest,
    ProgressReport, Refusal, ReplanRequest, Request, Response, State,
};

pub use board::Board;
use line::{Id, Link};
use serving::{Served, Serving};
pub use storage::{
    DIM, Grid, MAX_BLOB, MAX_BLOCKS, MAX_HEADER, MAX_POSTS, MAX_ROW, POP, Shared, Storage, Swarm,
};
use storage::{blob_error, capacities};

/// A scenario as the board keeps it: the header with any start, goal and
/// threat changes applied, and its grid spec (excess raised by the packing).
struct Active {
    header: BlobHeader,
}

/// A plan in flight: where the UAV is, where it heads, and the rest of its
/// last plan, resampled to the free waypoints (when warm).
struct Flight {
    position: Point,
    heading: f32,
    /// Free waypoints of the replan: near the goal, fewer than the
    /// scenario's ([`replan::waypoints_within`]).
    waypoints: u8,
    warm: Option<[(f32, f32, f32); MAX_FREE_WAYPOINTS]>,
}

/// How far [`replan::detour`] bends a warm route from a zone's axis, in
/// radii: clear of the zone, with room for the search's perturbations.
const DETOUR_MARGIN: f32 = 1.5;

/// Share of a deadline the schedule plans to use: the rest covers the last
/// iteration's spread and the answer.
const DEADLINE_SHARE: f32 = 0.9;

/// The board's state between requests.
pub struct App<'s, S, B> {
    link: Link<S, B>,
    storage: &'s mut Storage,
    upload: Option<(u32, u32)>,
    active: Option<Active>,
    last_plan: Option<PlanReply>,
    last_progress: Option<ProgressReport>,
    /// The last request answered and its answer: a client that lost the
    /// answer sends the same request again, and gets the same answer without
    /// the request being done twice (an `AddThreat` adds one zone).
    answered: Option<(Id, Response)>,
}

fn scenario<'b>(
    grid: &'b Grid,
    a: &Active,
    params: Params,
    threats: &[Threat],
) -> Result<Scenario<'b>, ScenarioError> {
    let t = Terrain::packed(a.header.spec, grid.view()).map_err(ScenarioError::Terrain)?;
    Scenario::new(t, params, threats)
}

impl<'s, S: Read + ReadReady + Write, B: Board> App<'s, S, B> {
    /// The app over a serial line, a board and their storage.
    pub fn new(serial: S, board: B, storage: &'s mut Storage) -> Self {
        App {
            link: Link {
                serial,
                board,
                deframer: Deframer::new(),
            },
            storage,
            upload: None,
            active: None,
            last_plan: None,
            last_progress: None,
            answered: None,
        }
    }

    /// Serves requests forever.
    /// Says it has started (and why), then serves requests forever.
    pub fn run(&mut self, reason: BootReason) -> ! {
        self.boot(reason);
        loop {
            self.serve();
        }
    }

    /// The serial line (a host test or server reads and writes it here).
    pub fn line(&mut self) -> &mut S {
        &mut self.link.serial
    }

    /// Sends the `Boot` event (at start, before serving).
    pub fn boot(&mut self, reason: BootReason) {
        log!(info, "boot: {}", reason);
        self.link.send(
            EVENT_SEQ,
            &Response::Boot {
                version: PROTOCOL_VERSION,
                reason,
            },
        );
    }

    /// Serves what the line holds: at most one request (and its plan, if it
    /// is one); returns `false` when no request was waiting.
    pub fn serve(&mut self) -> bool {
        let Some((id, req)) = self.link.poll() else {
            return false;
        };
        if let Some((done, r)) = &self.answered
            && *done == id
        {
            self.link.send(id.seq, r);
            return true;
        }
        let is_plan = matches!(req, Request::Plan(_));
        match self.handle(id, req) {
            Some(r) => {
                self.link.send(id.seq, &r);
                self.answered = Some((id, r));
            }
            // A plan was acknowledged when it started and has sent its
            // result as an event: a retry gets the Ack (GetPlan fetches
            // a lost result), and never runs it twice.
            None if is_plan => self.answered = Some((id, Response::Ack)),
            None => {}
        }
        true
    }

    // Out of line, as the requests below: the frames of the arms that do not
    // plan stay out of the planning chain's stack.
    #[inline(never)]
    fn handle(&mut self, id: Id, req: Request) -> Option<Response> {
        Some(match req {
            Request::Ping => Response::Pong {
                version: PROTOCOL_VERSION,
                capacities: capacities(),
            },
            Request::UploadBegin { len, crc } => {
                if len as usize > MAX_BLOB {
                    Response::Error(ErrorCode::CapacityExceeded)
                } else {
                    self.upload = Some((len, crc));
                    let st = &mut *self.storage;
                    st.receiver.reset(Some(len as u64));
                    if !matches!(st.shared, Shared::Staging(_)) {
                        st.shared = Shared::Staging(Packed::new());
                    }
                    Response::Ack
                }
            }
            Request::UploadChunk { offset, data } => self.chunk(offset, &data),
            Request::UploadEnd => self.commit(),
            Request::SetStart(p) => self.edit(|params, _| params.start = p),
            Request::SetGoal(p) => self.edit(|params, _| params.goal = p),
            Request::AddThreat(t) => {
                let full = self
                    .active
                    .as_ref()
                    .is_some_and(|a| a.header.threats.is_full());
                if full {
                    Response::Error(ErrorCode::CapacityExceeded)
                } else {
                    self.edit(|_, th| {
                        let _ = th.push(t);
                    })
                }
            }
            Request::ClearThreats => self.edit(|_, th| th.clear()),
            Request::RemoveThreat(k) => {
                let known = self
                    .active
                    .as_ref()
                    .map(|a| (k as usize) < a.header.threats.len());
                match known {
                    None => Response::Error(ErrorCode::NoScenario),
                    Some(false) => Response::Refused(Refusal::NoSuchZone(k)),
                    Some(true) => self.edit(|_, th| {
                        th.remove(k as usize);
                    }),
                }
            }
            Request::Plan(p) => return self.plan(id, p),
            Request::Replan(r) => return self.replan(id, r),
            Request::Cancel => Response::Error(ErrorCode::NoPlan),
            Request::GetStatus => Response::Status {
                state: if self.active.is_some() {
                    State::Idle
                } else {
                    State::Empty
                },
                progress: self.last_progress,
                stack_high_water: self.link.board.stack_high_water(),
            },
            Request::GetPlan => match &self.last_plan {
                Some(p) => Response::Plan(p.clone()),
                None => Response::Error(ErrorCode::NoPlan),
            },
            Request::Fault(f) => return self.link.board.fault(f),
        })
    }

    /// Takes the next bytes of the upload: chunks come in order (a repeat of
    /// bytes already taken is acknowledged and ignored), and each is checked
    /// and packed as it comes; an error ends the upload.
    fn chunk(&mut self, offset: u32, data: &[u8]) -> Response {
        let Some((len, _)) = self.upload else {
            return Response::Error(ErrorCode::BadUpload);
        };
        // u64: offset + len cannot wrap (a u32 sum did, and a slice panicked).
        let end = offset as u64 + data.len() as u64;
        let st = &mut *self.storage;
        let Shared::Staging(grid) = &mut st.shared else {
            return Response::Error(ErrorCode::BadUpload);
        };
        let got = st.receiver.received();
        if end > len as u64 || offset as u64 > got {
            return Response::Error(ErrorCode::BadUpload);
        }
        if end <= got {
            return Response::Ack;
        }
        if (offset as u64) < got {
            return Response::Error(ErrorCode::BadUpload);
        }
        match st.receiver.push(data, grid) {
            Ok(()) => Response::Ack,
            Err(e) => {
                self.upload = None;
                Response::Error(blob_error(e))
            }
        }
    }

    /// Checks the uploaded blob and makes it the active scenario.
    fn commit(&mut self) -> Response {
        let Some((len, crc)) = self.upload.take() else {
            return Response::Error(ErrorCode::BadUpload);
        };
        let st = &mut *self.storage;
        let Shared::Staging(grid) = &st.shared else {
            return Response::Error(ErrorCode::BadUpload);
        };
        if st.receiver.received() != len as u64 {
            return Response::Error(ErrorCode::BadUpload);
        }
        if st.receiver.whole_crc() != Some(crc) {
            log!(warn, "upload refused: CRC mismatch");
            return Response::Error(ErrorCode::UploadCrc);
        }
        let mut header = match st.receiver.finish(grid) {
            Ok(h) => h,
            Err(e) => return Response::Error(blob_error(e)),
        };
        if header.params.waypoints as usize * 3 > DIM {
            return Response::Error(ErrorCode::CapacityExceeded);
        }
        header.spec = receive::packed_spec(header.spec, grid);
        let cand = Active { header };
        if let Err(e) = scenario(grid, &cand, cand.header.params, &cand.header.threats) {
            return Response::Refused(e.into());
        }
        log!(
            info,
            "scenario accepted: {=u32} x {=u32} posts, {=usize} threats, packed rise {=u16} codes",
            cand.header.spec.nx,
            cand.header.spec.ny,
            cand.header.threats.len(),
            grid.rise()
        );
        st.active.copy_from(grid);
        self.active = Some(cand);
        self.last_plan = None;
        Response::Ack
    }

    /// Applies a change to the active scenario if the result is still valid.
    // Out of line: each keeps its scenario copies in its own frame, not
    // in `handle`'s, which every request would then pay for.
    #[inline(never)]
    fn edit(
        &mut self,
        f: impl FnOnce(&mut Params, &mut Vec<Threat, { scarab_core::scenario::MAX_THREATS }>),
    ) -> Response {
        let Some(a) = &self.active else {
            return Response::Error(ErrorCode::NoScenario);
        };
        let (mut params, mut threats) = (a.header.params, a.header.threats.clone());
        f(&mut params, &mut threats);
        if let Err(e) = scenario(&self.storage.active, a, params, &threats) {
            return Response::Refused(e.into());
        }
        if let Some(a) = &mut self.active {
            a.header.params = params;
            a.header.threats = threats;
        }
        Response::Ack
    }

    /// Runs a plan to its end, serving the serial line between iterations.
    // Out of line: each keeps its scenario copies in its own frame, not
    // in `handle`'s, which every request would then pay for.
    #[inline(never)]
    fn plan(&mut self, id: Id, req: PlanRequest) -> Option<Response> {
        let Some(a) = self.active.take() else {
            return Some(Response::Error(ErrorCode::NoScenario));
        };
        let r = self.plan_on(id, &a, req, None);
        self.active = Some(a);
        r
    }

    /// Plans from where the UAV is, warm-started from the rest of the last
    /// plan; the position becomes the scenario's start once the plan runs.
    // Out of line: each keeps its scenario copies in its own frame, not
    // in `handle`'s, which every request would then pay for.
    #[inline(never)]
    fn replan(&mut self, id: Id, r: ReplanRequest) -> Option<Response> {
        let Some(mut a) = self.active.take() else {
            return Some(Response::Error(ErrorCode::NoScenario));
        };
        let Some(last) = &self.last_plan else {
            self.active = Some(a);
            return Some(Response::Error(ErrorCode::NoPlan));
        };
        let p = a.header.params;
        let waypoints = replan::waypoints_within(r.position, p.goal, p.limits.leg_min, p.waypoints);
        let route = replan::rest_of_route(
            r.position,
            &last.waypoints,
            r.next_waypoint as usize,
            p.goal,
            (waypoints as usize).min(DIM / 3),
        );
        let flight = Flight {
            position: r.position,
            heading: r.heading,
            waypoints,
            warm: r.warm.then_some(route),
        };
        let res = self.plan_on(id, &a, r.plan, Some(flight));
        if res.is_none() {
            a.header.params.start = r.position;
        }
        self.active = Some(a);
        res
    }

    // Out of line: each keeps its scenario copies in its own frame, not
    // in `handle`'s, which every request would then pay for.
    #[inline(never)]
    fn plan_on(
        &mut self,
        id: Id,
        a: &Active,
        req: PlanRequest,
        flight: Option<Flight>,
    ) -> Option<Response> {
        if req.pop as usize > POP {
            let capacity = POP as u16;
            let e = OptimError::PopulationTooLarge { capacity };
            return Some(Response::Refused(Refusal::Search(e)));
        }
        let Storage { active, shared, .. } = &mut *self.storage;
        let mut params = a.header.params;
        if let Some(f) = &flight {
            params.start = f.position;
            params.waypoints = f.waypoints;
        }
        let mut sc = match scenario(active, a, params, &a.header.threats) {
            Ok(sc) => sc,
            Err(e) => return Some(Response::Refused(e.into())),
        };
        if sc.set_heading(flight.as_ref().map(|f| f.heading)).is_err() {
            return Some(Response::Refused(Refusal::Heading));
        }
        let pop = req.pop as usize;
        let params = match req.algorithm {
            Algorithm::Dbo => DboParams::dbo(pop),
            Algorithm::Sdbo => DboParams::sdbo(pop),
            Algorithm::Emsdbo => DboParams::emsdbo(pop),
        };
        let swarm = match shared {
            Shared::Swarm(s) => {
                s.reset(params);
                s
            }
            other => {
                *other = Shared::Swarm(Swarm::new(params));
                match other {
                    Shared::Swarm(s) => s,
                    _ => return Some(Response::Error(ErrorCode::Busy)),
                }
            }
        };
        if let Some((f, route)) = flight.as_ref().and_then(|f| Some((f, f.warm?))) {
            // The old route bent round the zones it cuts, either way round
            // the first, and perturbations of 5 % of each bound's width
            // around both.
            let n = sc.waypoints().min(DIM / 3);
            let mut x = [[0f32; DIM]; 2];
            // Both ways are one route when it cuts no zone: start from it once.
            let mut ways = 2;
            for (far, x) in [false, true].into_iter().zip(x.iter_mut()) {
                let mut bent = route;
                let bends = replan::detour(
                    (f.position, sc.params().goal),
                    &mut bent[..n],
                    sc.threats(),
                    (DETOUR_MARGIN, sc.params().limits.turn_max),
                    sc.extent(),
                    far,
                    (
                        |x, y| sc.terrain().bilinear::<f32>(x, y),
                        sc.terrain().spec().excess,
                    ),
                );
                // `sc` starts at the position: legs aimed from there.
                a.header
                    .encoding
                    .encode_within(&sc, &bent[..n], &mut x[..3 * n]);
                if bends == 0 {
                    ways = 1;
                    break;
                }
            }
            swarm.warm_start(&[&x[0][..3 * n], &x[1][..3 * n]][..ways], 0.05);
        }
        let cost = AnyCost::<f32>::with_weights(a.header.cost, &sc, pop, &a.header.weights);
        let mut problem = PathProblem::new(&sc, a.header.encoding, cost);
        // The board reports the best plan, not the trade-offs: a candidate
        // as costly as its feasible parent need not be walked.
        problem.keep_archive = false;
        let dim = problem.dim();
        let budget = Budget {
            evaluations: req.evaluations as u64,
            iterations: req.iterations,
        };
        let mut run = match Run::new(swarm, &problem, budget, req.seed) {
            Ok(r) => r,
            Err(e) => return Some(Response::Refused(Refusal::Search(e))),
        };
        self.link.send(id.seq, &Response::Ack);
        let t0 = self.link.board.now_ms();
        log!(
            info,
            "plan: {} seed {=u64}, {=u32} evaluations",
            req.algorithm,
            req.seed,
            req.evaluations
        );
        self.link.board.plan_started();
        let mut ended = Ended::Completed;
        let mut served = Served {
            inner: problem,
            line: Serving {
                link: &mut self.link,
                plan: id,
                report: self.last_progress,
                last_plan: self.last_plan.clone(),
                cancel: false,
            },
            count: 0,
        };
        while let Some(p) = run.step(&mut served) {
            let report = ProgressReport {
                iteration: p.iteration,
                planned: p.planned,
                evaluations: p.evaluations as u32,
                best_cost: p.best.cost,
                best_violation: p.best.violation,
            };
            self.last_progress = Some(report);
            let line = &mut served.line;
            line.report = Some(report);
            if req.progress_every > 0 && p.iteration % req.progress_every as u32 == 0 {
                line.link.send(EVENT_SEQ, &Response::Progress(report));
            }
            // Serve the line between iterations (and inside them: `Served`).
            line.serve();
            if line.cancel && run.finished().is_none() {
                run.stop();
                ended = Ended::Cancelled;
            }
            if let Some(d) = req.deadline_ms
                && run.finished().is_none()
            {
                let spent = line.link.board.now_ms().saturating_sub(t0);
                if spent >= d as u64 {
                    run.stop();
                    ended = Ended::Deadline;
                } else if req.deadline_aware && p.iteration > 0 && spent > 0 {
                    // The iterations the measured rate allows in the rest of
                    // the deadline (u32 and f32: no software f64 on the board).
                    let per_iteration = spent as f32 / p.iteration as f32;
                    let left = (d as f32 * DEADLINE_SHARE - spent as f32).max(0.0);
                    let more = (left / per_iteration) as u32;
                    run.set_planned(p.iteration.saturating_add(more), dim);
                }
            }
        }
        let mut problem = served.inner;
        self.link.board.plan_finished();
        if run.finished() != Some(StopReason::Stopped) {
            ended = Ended::Completed;
        }
        let progress = run.progress();
        let mut x = [0f32; DIM];
        let dim = run.best_x().len();
        x[..dim].copy_from_slice(run.best_x());
        let (path, e) = problem.inspect(&x[..dim]);
        let pts = path.points();
        let mut wps = Vec::new();
        for p in &pts[1..pts.len() - 1] {
            let _ = wps.push([p.x, p.y, p.z_agl]);
        }
        let reply = PlanReply {
            ended,
            feasible: e.fitness.is_feasible(),
            cost: e.fitness.cost,
            violation: e.fitness.violation,
            terms: e.terms,
            min_response_time: e.min_response_time,
            evaluations: progress.evaluations as u32,
            iterations: progress.iteration,
            waypoints: wps,
        };
        log!(
            info,
            "plan ended ({}): cost {=f32}, violation {=f32}, {=u32} evaluations",
            ended,
            reply.cost,
            reply.violation,
            reply.evaluations
        );
        self.last_plan = Some(reply.clone());
        self.link.send(EVENT_SEQ, &Response::Plan(reply));
        None
    }
}
