//! The companion's state on the board's protocol: `scarab companion
//! --status ADDR` answers `scarab console --tcp ADDR` with what its planner
//! does (`status`: planning or idle, the last replan's progress) and the
//! route the vehicle flies (`get`). The line is read-only: the planner
//! follows the autopilot's fence, and any other request is refused
//! ([`ErrorCode::ReadOnly`]). One client at a time; a new one takes the line.

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crate::error::{Context, Result};
use scarab_proto::frame::{self, Deframer, FrameError, MAX_FRAME, MAX_PAYLOAD};
use scarab_proto::message::{
    self, Capacities, EVENT_SEQ, Envelope, ErrorCode, PROTOCOL_VERSION, PlanReply, ProgressReport,
    Request, Response, State,
};

/// What the status line shows, kept up to date by the companion's loop.
#[derive(Clone, Debug)]
pub struct Shown {
    /// Planning while a replan runs, else idle.
    pub state: State,
    /// The last plan's or replan's figures.
    pub progress: Option<ProgressReport>,
    /// The route the vehicle holds (verified), as the planner answered it.
    pub route: Option<PlanReply>,
}

impl Default for Shown {
    fn default() -> Self {
        Shown {
            state: State::Idle,
            progress: None,
            route: None,
        }
    }
}

/// The figures of `r` as a progress report.
pub fn progress_of(r: &PlanReply) -> ProgressReport {
    ProgressReport {
        iteration: r.iterations,
        planned: r.iterations,
        evaluations: r.evaluations,
        best_cost: r.cost,
        best_violation: r.violation,
    }
}

/// Listens on `addr` and answers in a thread; returns the address bound
/// (port 0 picks one).
pub fn serve(addr: &str, shown: Arc<Mutex<Shown>>) -> Result<SocketAddr> {
    let listener =
        TcpListener::bind(addr).with_context(|| format!("--status: cannot listen on {addr}"))?;
    let at = listener.local_addr()?;
    std::thread::spawn(move || {
        for s in listener.incoming().flatten() {
            // A client is answered until it leaves or goes quiet for 5 min;
            // the next waits in the backlog meanwhile.
            answer(s, &shown);
        }
    });
    Ok(at)
}

/// Answers one client until it leaves.
fn answer(mut s: TcpStream, shown: &Mutex<Shown>) {
    let _ = s.set_read_timeout(Some(Duration::from_secs(300)));
    let mut deframer = Deframer::new();
    let mut buf = [0u8; 4096];
    loop {
        let n = match s.read(&mut buf) {
            Ok(0) => return,
            Ok(n) => n,
            Err(e) if e.kind() == ErrorKind::Interrupted => continue,
            Err(_) => return,
        };
        for &b in &buf[..n] {
            let (seq, r) = match deframer.push(b) {
                None => continue,
                Some(Ok(p)) => match message::from_bytes::<Request>(p) {
                    Some(env) if env.version == PROTOCOL_VERSION => {
                        (env.seq, reply(&env.body, shown))
                    }
                    Some(env) => (env.seq, Response::Error(ErrorCode::BadVersion)),
                    None => (EVENT_SEQ, Response::Error(ErrorCode::UnknownRequest)),
                },
                Some(Err(FrameError::BadCrc)) => (EVENT_SEQ, Response::Error(ErrorCode::BadCrc)),
                Some(Err(FrameError::Oversize)) => {
                    (EVENT_SEQ, Response::Error(ErrorCode::Oversize))
                }
                Some(Err(_)) => (EVENT_SEQ, Response::Error(ErrorCode::BadFrame)),
            };
            if send(&mut s, seq, r).is_err() {
                return;
            }
        }
    }
}

/// The answer to `r`.
fn reply(r: &Request, shown: &Mutex<Shown>) -> Response {
    let Ok(now) = shown.lock().map(|g| g.clone()) else {
        return Response::Error(ErrorCode::Busy);
    };
    match r {
        Request::Ping => Response::Pong {
            version: PROTOCOL_VERSION,
            capacities: Capacities {
                blob_bytes: scarab_service::MAX_BLOB as u32,
                posts: scarab_service::MAX_POSTS as u32,
                threats: scarab_core::scenario::MAX_THREATS as u16,
                waypoints: (scarab_service::DIM / 3) as u8,
                pop: scarab_service::POP as u16,
            },
        },
        Request::GetStatus => Response::Status {
            state: now.state,
            progress: now.progress,
            stack_high_water: 0,
        },
        Request::GetPlan => match now.route {
            Some(p) => Response::Plan(p),
            None => Response::Error(ErrorCode::NoPlan),
        },
        _ => Response::Error(ErrorCode::ReadOnly),
    }
}

fn send(s: &mut TcpStream, seq: u16, body: Response) -> std::io::Result<()> {
    let mut payload = [0u8; MAX_PAYLOAD];
    let env = Envelope {
        version: PROTOCOL_VERSION,
        seq,
        body,
    };
    let Some(p) = message::to_bytes(&env, &mut payload) else {
        return Ok(());
    };
    let mut out = [0u8; MAX_FRAME];
    match frame::encode(p, &mut out) {
        Some(n) => s.write_all(&out[..n]),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scarab_proto::client::Client;

    #[test]
    fn a_console_sees_the_state_and_the_route_and_cannot_change_them() {
        let shown = Arc::new(Mutex::new(Shown::default()));
        let at = serve("127.0.0.1:0", shown.clone()).unwrap();
        let s = TcpStream::connect(at).unwrap();
        s.set_read_timeout(Some(Duration::from_millis(20))).unwrap();
        let mut c = Client::new(s);
        c.sync(Duration::from_secs(10)).unwrap();
        let mut quiet = |_: u16, _: &Response| {};
        assert_eq!(
            c.call(&Request::GetPlan, &mut quiet).unwrap(),
            Response::Error(ErrorCode::NoPlan)
        );
        let route = PlanReply {
            ended: scarab_proto::message::Ended::Completed,
            feasible: true,
            cost: 0.5,
            violation: 0.0,
            terms: [0.0; 6],
            min_response_time: 3.0,
            evaluations: 1234,
            iterations: 40,
            waypoints: heapless::Vec::from_slice(&[[1.0, 2.0, 30.0]]).unwrap(),
        };
        {
            let mut g = shown.lock().unwrap();
            g.state = State::Planning;
            g.progress = Some(progress_of(&route));
            g.route = Some(route.clone());
        }
        match c.call(&Request::GetStatus, &mut quiet).unwrap() {
            Response::Status {
                state, progress, ..
            } => {
                assert_eq!(state, State::Planning);
                assert_eq!(progress.unwrap().evaluations, 1234);
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(
            c.call(&Request::GetPlan, &mut quiet).unwrap(),
            Response::Plan(route)
        );
        assert_eq!(
            c.call(&Request::ClearThreats, &mut quiet).unwrap(),
            Response::Error(ErrorCode::ReadOnly)
        );
    }
}
