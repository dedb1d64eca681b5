//! The ranks of an MPI job (`mpirun -np K host-example pbe ...`) as a [`Group`]: rsmpi over
//! the system's MPI library (OpenMPI in CI). Only the `mpi` feature builds this; the
//! distribution itself is [`super::distribution`].

use super::distribution::Group;
use mpi::datatype::PartitionMut;
use mpi::environment::Universe;
use mpi::topology::SimpleCommunicator;
use mpi::traits::{Communicator, CommunicatorCollectives};
use mpi::Count;

/// `MPI_COMM_WORLD`; MPI is finalised when this is dropped.
pub struct World {
    world: SimpleCommunicator,
    _universe: Universe,
}

impl World {
    /// Initialises MPI (a process started without `mpirun` is a world of one).
    pub fn initialize() -> Result<Self, String> {
        let universe = mpi::initialize().ok_or("MPI was already initialised")?;
        Ok(Self {
            world: universe.world(),
            _universe: universe,
        })
    }
}

impl Group for World {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    fn size(&self) -> usize {
        self.world.size() as usize
    }

    /// The lengths first (`MPI_Allgather`), then the bytes (`MPI_Allgatherv`).
    fn all_gather(&self, part: &[u8]) -> Vec<Vec<u8>> {
        let mut counts: Vec<Count> = vec![0; self.size()];
        self.world
            .all_gather_into(&(part.len() as Count), &mut counts[..]);
        let displacements: Vec<Count> = counts
            .iter()
            .scan(0, |offset, &n| {
                let at = *offset;
                *offset += n;
                Some(at)
            })
            .collect();
        let total = counts.iter().map(|&n| n as usize).sum();
        let mut bytes = vec![0u8; total];
        {
            let mut partition = PartitionMut::new(&mut bytes[..], &counts[..], &displacements[..]);
            self.world.all_gather_varcount_into(part, &mut partition);
        }
        displacements
            .iter()
            .zip(&counts)
            .map(|(&at, &n)| bytes[at as usize..(at + n) as usize].to_vec())
            .collect()
    }
}
