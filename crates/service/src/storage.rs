//! The capacities of the request handling and the memory it keeps, owned by
//! the caller: the active terrain packed at a byte a post, and one area
//! shared by an upload in progress and the swarm.

use scarab_core::blob;
use scarab_core::optim::dbo::Dbo;
use scarab_core::packed::Packed;
use scarab_core::receive::Receiver;
use scarab_proto::message::{Capacities, ErrorCode};

/// Most DEM posts a scenario may carry (128 x 128).
pub const MAX_POSTS: usize = 16_384;
/// Most blocks of 8 x 8 posts (a 128 x 128 grid has 256).
pub const MAX_BLOCKS: usize = 256;
/// Longest blob header (postcard) an upload may carry.
pub const MAX_HEADER: usize = 1024;
/// Most posts along a row: an upload is packed in bands of 8 rows.
pub const MAX_ROW: usize = 128;
/// Largest blob an upload may carry, bytes.
pub const MAX_BLOB: usize = blob::FIXED_LEN + MAX_HEADER + 2 * MAX_POSTS + blob::CRC_LEN;
/// Largest population.
pub const POP: usize = 32;
/// Largest dimension: 10 free waypoints x 3.
pub const DIM: usize = 30;

/// The swarm the board plans with.
pub type Swarm = Dbo<f32, POP, DIM>;

/// A terrain as the board keeps it: a byte a post ([`scarab_core::packed`]).
pub type Grid = Packed<MAX_POSTS, MAX_BLOCKS>;

/// The memory that holds either the upload being received or the swarm: an
/// upload cannot arrive while a plan runs (it is `Busy`), and a plan needs no
/// staging, so the two share it and a board needs one 17 KB area less.
#[allow(clippy::large_enum_variant)]
pub enum Shared {
    /// Neither (at start).
    Free,
    /// The grid an upload is packed into, copied to the active one when the
    /// whole blob checks out.
    Staging(Grid),
    /// The optimizer's state while (and after) a plan runs.
    Swarm(Swarm),
}

/// Everything the request handling stores, owned by the caller (a static on
/// the board, a box on a host): about 37 KB at the capacities above. All zero
/// bytes when new, so a static one costs no flash.
pub struct Storage {
    /// The active scenario's terrain.
    pub(crate) active: Grid,
    /// The upload in progress, or the swarm.
    pub(crate) shared: Shared,
    /// The upload's decoder (its header bytes and a band of 8 rows).
    pub(crate) receiver: Receiver<MAX_HEADER, { 8 * MAX_ROW }>,
}

impl Default for Storage {
    fn default() -> Self {
        Self::new()
    }
}

impl Storage {
    /// Empty storage.
    pub const fn new() -> Self {
        Storage {
            active: Packed::new(),
            shared: Shared::Free,
            receiver: Receiver::new(),
        }
    }
}

/// What the board holds at most, for the `Pong`.
pub(crate) fn capacities() -> Capacities {
    Capacities {
        blob_bytes: MAX_BLOB as u32,
        posts: MAX_POSTS as u32,
        threats: scarab_core::scenario::MAX_THREATS as u16,
        waypoints: (DIM / 3) as u8,
        pop: POP as u16,
    }
}

/// The protocol's code for a refused blob.
pub(crate) fn blob_error(e: blob::BlobError) -> ErrorCode {
    match e {
        blob::BlobError::CapacityExceeded { .. } => ErrorCode::CapacityExceeded,
        _ => ErrorCode::BadBlob,
    }
}
