//! The line while a plan runs: the plan's problem serves the line every few
//! evaluations, so that pings, status and cancel are answered in every phase.

use embedded_io::{Read, ReadReady, Write};
use scarab_core::problem::Problem;
use scarab_proto::message::{
    ErrorCode, PROTOCOL_VERSION, PlanReply, ProgressReport, Request, Response, State,
};

use crate::board::Board;
use crate::line::{Id, Link};
use crate::storage::capacities;

/// The line while a plan runs: pings, status, cancel and the last plan are
/// answered, anything else is `Busy`, and repeats of the plan request itself
/// are ignored (its answer comes when it ends).
pub(crate) struct Serving<'l, S, B> {
    pub(crate) link: &'l mut Link<S, B>,
    pub(crate) plan: Id,
    pub(crate) report: Option<ProgressReport>,
    pub(crate) last_plan: Option<PlanReply>,
    pub(crate) cancel: bool,
}

impl<S: Read + ReadReady + Write, B: Board> Serving<'_, S, B> {
    pub(crate) fn serve(&mut self) {
        while let Some((id, r)) = self.link.poll() {
            if id == self.plan {
                continue;
            }
            let reply = match r {
                Request::Ping => Response::Pong {
                    version: PROTOCOL_VERSION,
                    capacities: capacities(),
                },
                Request::GetStatus => Response::Status {
                    state: State::Planning,
                    progress: self.report,
                    stack_high_water: self.link.board.stack_high_water(),
                },
                Request::Cancel => {
                    self.cancel = true;
                    Response::Ack
                }
                Request::GetPlan => match &self.last_plan {
                    Some(p) => Response::Plan(p.clone()),
                    None => Response::Error(ErrorCode::NoPlan),
                },
                _ => Response::Error(ErrorCode::Busy),
            };
            self.link.send(id.seq, &reply);
        }
    }
}

/// How many evaluations pass between two services of the line inside an
/// iteration (an initialization is a whole population's worth: 100
/// evaluations, tens of milliseconds on the board).
pub(crate) const SERVE_EVERY: u32 = 8;

/// The plan's problem, serving the line every [`SERVE_EVERY`] evaluations, so
/// that status and cancel are answered in every phase of a plan.
pub(crate) struct Served<'l, P, S, B> {
    pub(crate) inner: P,
    pub(crate) line: Serving<'l, S, B>,
    pub(crate) count: u32,
}

impl<P: Problem<f32>, S: Read + ReadReady + Write, B: Board> Problem<f32> for Served<'_, P, S, B> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    fn lower(&self, j: usize) -> f32 {
        self.inner.lower(j)
    }

    fn upper(&self, j: usize) -> f32 {
        self.inner.upper(j)
    }

    fn evaluate(&mut self, x: &[f32]) -> scarab_core::Fitness<f32> {
        self.count = self.count.wrapping_add(1);
        if self.count.is_multiple_of(SERVE_EVERY) {
            self.line.serve();
        }
        self.inner.evaluate(x)
    }

    fn evaluate_against(
        &mut self,
        x: &[f32],
        reference: &scarab_core::Fitness<f32>,
    ) -> scarab_core::problem::Judged<f32> {
        self.count = self.count.wrapping_add(1);
        if self.count.is_multiple_of(SERVE_EVERY) {
            self.line.serve();
        }
        self.inner.evaluate_against(x, reference)
    }
}
