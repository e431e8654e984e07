//! The planner the companion asks: the board's own request handling
//! (`scarab-service`'s [`App`], as `scarab serve` runs it) in a thread of
//! this process, over a socket pair, so a replan in flight is the board's
//! replan to the bit (its capacities, its warm start from the rest of the
//! route, its deadline-aware schedule), and the plan it answers is turned
//! into a plan record on the host and evaluated again before any mission
//! is written from it.

use std::os::unix::net::UnixStream;
use std::time::Duration;

use crate::error::{Context, Result, bail};
use scarab_core::scenario::Point;
use scarab_core::threat::Threat;
use scarab_proto::client::Client;
use scarab_proto::message::{BootReason, PlanReply, PlanRequest, ReplanRequest, Request, Response};
use scarab_service::mem::HostBoard;
use scarab_service::{App, Storage};

use crate::mission::gate::{self, Checked, GateError};
use crate::record::{HomeRecord, PlanRecord};
use crate::scenario::OwnedScenario;

/// One end of the socket pair as the board's serial line; bytes a
/// readiness probe read wait in `pending` for the next read.
struct Line {
    sock: UnixStream,
    pending: std::collections::VecDeque<u8>,
}

impl embedded_io::ErrorType for Line {
    type Error = embedded_io::ErrorKind;
}

impl embedded_io::ReadReady for Line {
    fn read_ready(&mut self) -> Result<bool, Self::Error> {
        use std::io::Read;
        if self.pending.is_empty() {
            let mut b = [0u8; 512];
            let _ = self.sock.set_nonblocking(true);
            if let Ok(n) = self.sock.read(&mut b) {
                self.pending.extend(&b[..n]);
            }
            let _ = self.sock.set_nonblocking(false);
        }
        Ok(!self.pending.is_empty())
    }
}

impl embedded_io::Read for Line {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
        use std::io::Read;
        if !self.pending.is_empty() {
            let n = buf.len().min(self.pending.len());
            for (b, x) in buf.iter_mut().zip(self.pending.drain(..n)) {
                *b = x;
            }
            return Ok(n);
        }
        Ok(self.sock.read(buf).unwrap_or(0))
    }
}

impl embedded_io::Write for Line {
    fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
        use std::io::Write;
        let _ = self.sock.write_all(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// The board's request handling, running in its own thread.
pub struct Planner {
    client: Client<UnixStream>,
    /// The scenario as uploaded, with the zones the planner holds now.
    pub scenario: OwnedScenario,
    /// How many of `scenario.threats` are the scenario's own (the rest are
    /// the fence's).
    own_zones: usize,
    /// The zone capacity the board reported.
    pub capacity: usize,
}

/// A plan the board made, as a record evaluated again on the host.
pub struct Planned {
    /// The board's answer.
    pub reply: PlanReply,
    /// The record: the host's evaluation of the same waypoints on the same
    /// packed terrain, zones and heading.
    pub record: PlanRecord,
    /// The record through the export's safety gate, against that scenario:
    /// what a mission can be made of.
    pub checked: Result<Checked, GateError>,
}

impl Planner {
    /// Starts the request handling and uploads `scenario` to it.
    pub fn start(scenario: OwnedScenario) -> Result<Self> {
        let (a, b) = UnixStream::pair().context("cannot make the planner's socket pair")?;
        std::thread::Builder::new()
            .name("scarab-service".into())
            .spawn(move || {
                let mut storage = Box::new(Storage::new());
                let mut app = App::new(
                    Line {
                        sock: b,
                        pending: Default::default(),
                    },
                    HostBoard::wall_clock(),
                    &mut storage,
                );
                app.boot(BootReason::PowerOn);
                loop {
                    if !app.serve() {
                        std::thread::sleep(Duration::from_micros(200));
                    }
                }
            })
            .context("cannot start the planner thread")?;
        a.set_read_timeout(Some(Duration::from_millis(20)))?;
        let mut client = Client::new(a);
        client
            .sync(Duration::from_secs(5))
            .map_err(|e| crate::error::err!("the planner does not answer: {e}"))?;
        client.timeout = Duration::from_secs(60);
        let blob = scenario.transit_blob()?;
        let r = client
            .upload(&blob)
            .map_err(|e| crate::error::err!("the scenario upload to the planner failed: {e}"))?;
        if r != Response::Ack {
            bail!(
                "the planner refused the scenario {} ({r:?}): it must fit the board's capacities (128 x 128 posts)",
                scenario.name
            );
        }
        let capacity = match client.call(&Request::Ping, &mut |_, _| {}) {
            Ok(Response::Pong { capacities, .. }) => capacities.threats as usize,
            other => bail!("the planner does not say its capacities: {other:?}"),
        };
        let own_zones = scenario.threats.len();
        Ok(Planner {
            client,
            scenario,
            own_zones,
            capacity,
        })
    }

    /// Zones the fence may still take.
    pub fn free_zones(&self) -> usize {
        self.capacity.saturating_sub(self.own_zones)
    }

    /// Replaces the fence's zones with `walls` (the scenario's own stay).
    pub fn set_fence(&mut self, walls: &[Threat]) -> Result<()> {
        if walls.len() > self.free_zones() {
            bail!(
                "the fence needs {} zones, the planner holds {} beside the scenario's {}",
                walls.len(),
                self.free_zones(),
                self.own_zones
            );
        }
        self.call(&Request::ClearThreats)?;
        let own: Vec<Threat> = self.scenario.threats[..self.own_zones].to_vec();
        for t in own.iter().chain(walls) {
            self.call(&Request::AddThreat(*t))?;
        }
        self.scenario.threats = own.into_iter().chain(walls.iter().copied()).collect();
        Ok(())
    }

    fn call(&mut self, r: &Request) -> Result<()> {
        match self.client.call(r, &mut |_, _| {}) {
            Ok(Response::Ack) => Ok(()),
            Ok(other) => bail!("the planner refused {r:?}: {other:?}"),
            Err(e) => bail!("the planner does not answer: {e}"),
        }
    }

    /// Runs a plan-like request to its end.
    fn run(&mut self, r: &Request) -> Result<PlanReply> {
        let a = self
            .client
            .call(r, &mut |_, _| {})
            .map_err(|e| crate::error::err!("the planner does not answer: {e}"))?;
        if a != Response::Ack {
            bail!("the planner refused the plan: {a:?}");
        }
        let end = self
            .client
            .wait_event(
                Duration::from_secs(600),
                &|r| matches!(r, Response::Plan(_)),
                &mut |_, _| {},
            )
            .map_err(|e| crate::error::err!("the planner did not finish: {e}"))?;
        match end {
            Response::Plan(p) => Ok(p),
            other => bail!("the planner answered {other:?}"),
        }
    }

    /// Plans from the scenario's start.
    pub fn plan(&mut self, req: PlanRequest) -> Result<Planned> {
        let reply = self.run(&Request::Plan(req))?;
        let (record, checked) = self.record(&reply, self.scenario.params.start, None, None)?;
        Ok(Planned {
            reply,
            record,
            checked,
        })
    }

    /// Plans again from `position` heading `heading` (radians from +x), the
    /// last plan's free waypoints before `next` behind; `home` is where the
    /// vehicle armed.
    pub fn replan(&mut self, r: ReplanRequest, home: Option<HomeRecord>) -> Result<Planned> {
        let reply = self.run(&Request::Replan(r))?;
        let (record, checked) = self.record(&reply, r.position, Some(r.heading), home)?;
        Ok(Planned {
            reply,
            record,
            checked,
        })
    }

    /// The record of `reply`: its waypoints evaluated on the host, on the
    /// terrain as the board packed it, from `start` and `heading`; and the
    /// record through the safety gate on that scenario.
    fn record(
        &self,
        reply: &PlanReply,
        start: Point,
        heading: Option<f32>,
        home: Option<HomeRecord>,
    ) -> Result<(PlanRecord, Result<Checked, GateError>)> {
        let b = crate::plan::eval::board_record(
            &self.scenario,
            &reply.waypoints,
            Some(start),
            heading,
            None,
        )?;
        let (mut r, packed) = (b.record, b.packed);
        r.home = home;
        r.algorithm = "companion".into();
        r.evaluations = u64::from(reply.evaluations);
        r.iterations = reply.iterations;
        let checked = gate::check_on(r.clone(), &packed);
        Ok((r, checked))
    }
}

impl Planner {
    /// The ground under `(x, y)` as the board's packed terrain gives it.
    pub fn ground(&self, x: f64, y: f64) -> Option<f64> {
        let packed = self.scenario.packed().ok()?;
        let sc = packed.scenario().ok()?;
        sc.terrain()
            .bilinear::<f32>(x as f32, y as f32)
            .map(f64::from)
    }
}
