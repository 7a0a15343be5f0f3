//! The particle swarm's side of an optimisation: argmin's `ParticleSwarm` (SPSO 2011) over the
//! unit cube, seeded Xoshiro256++, whose cost function evaluates a whole generation as one
//! parallel study and keeps the history and the best feasible point in the order of evaluation.

use super::{Evaluation, Problem, Progress};
use crate::{Error, Result};
use argmin::core::{CostFunction, Executor};
use argmin::solver::particleswarm::ParticleSwarm;
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::SeedableRng;
use std::cell::RefCell;
use std::sync::atomic::AtomicBool;

/// The cost function the swarm sees: each generation is one parallel study; the history and
/// the best are kept here, in the order of evaluation.
struct Swarm<'a> {
    problem: &'a Problem,
    stop: &'a AtomicBool,
    progress: &'a (dyn Fn(Progress) + Sync),
    history: RefCell<Vec<Evaluation>>,
    /// The best feasible point so far (unit-cube position, objective).
    best: RefCell<Option<(Vec<f64>, f64)>>,
    /// The error that ended the optimisation (a stop), returned to the caller.
    error: RefCell<Option<Error>>,
}

impl CostFunction for &Swarm<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        Ok(self.bulk_cost(std::slice::from_ref(x))?[0])
    }

    fn bulk_cost<P>(&self, params: &[P]) -> std::result::Result<Vec<f64>, argmin::core::Error>
    where
        P: std::borrow::Borrow<Vec<f64>>,
    {
        let points: Vec<Vec<f64>> = params.iter().map(|p| p.borrow().clone()).collect();
        let evaluated = match self.problem.evaluate(&points, self.stop, self.progress) {
            Ok(e) => e,
            Err(e) => {
                let msg = e.to_string();
                *self.error.borrow_mut() = Some(e);
                return Err(argmin::core::Error::msg(msg));
            }
        };
        let mut history = self.history.borrow_mut();
        let mut best = self.best.borrow_mut();
        let mut costs = Vec::with_capacity(points.len());
        for (x, p) in points.into_iter().zip(evaluated) {
            if let (true, Some(o)) = (p.feasible, p.objective)
                && best.as_ref().is_none_or(|b| o < b.1)
            {
                *best = Some((x, o));
            }
            costs.push(self.problem.cost(&p));
            let n = history.len() + 1;
            let best_so_far = best.as_ref().map(|b| b.1);
            history.push(Evaluation {
                evaluation: n,
                parameters: p.parameters,
                objective: p.objective,
                feasible: p.feasible,
                best_so_far,
            });
            (self.progress)(Progress::Evaluated {
                evaluation: n,
                best: best_so_far,
            });
        }
        Ok(costs)
    }
}

/// Flies the swarm over `generations` generations of `particles` points in the unit cube:
/// the history of every evaluation and the best feasible point's unit-cube position. An error
/// of an evaluation (a stop) ends it and is returned as it was.
pub(super) fn fly(
    problem: &Problem,
    stop: &AtomicBool,
    progress: &(dyn Fn(Progress) + Sync),
    particles: usize,
    generations: usize,
) -> Result<(Vec<Evaluation>, Option<Vec<f64>>)> {
    let k = problem.bounds.len();
    let swarm = Swarm {
        problem,
        stop,
        progress,
        history: RefCell::new(Vec::new()),
        best: RefCell::new(None),
        error: RefCell::new(None),
    };
    let solver = ParticleSwarm::new((vec![0.0; k], vec![1.0; k]), particles)
        .with_rng_generator(Xoshiro256PlusPlus::seed_from_u64(problem.seed));
    let ran = Executor::new(&swarm, solver)
        .configure(|s| s.max_iters(generations as u64 - 1))
        .run();
    if let Some(e) = swarm.error.borrow_mut().take() {
        return Err(e);
    }
    if let Err(e) = ran {
        return Err(Error::Run(format!("the optimiser failed: {e}")));
    }
    Ok((
        swarm.history.into_inner(),
        swarm.best.into_inner().map(|(x, _)| x),
    ))
}
