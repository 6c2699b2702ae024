//! Choosing among the minimal strategies: by weights β (paper Prop. 2) and by
//! walking a chosen entry's continuation to the goal.
//!
//! Rule: from a state, the entry with the smallest Σ βᵢ·Lᵢ; among equal sums
//! (equal to a relative 1e-9, so rounding cannot split a tie differently at
//! different states) the one listed first, i.e. the lexicographically
//! smallest loss vector (entries are sorted that way). Following a selected
//! strategy's continuation and re-selecting at the next state give the same
//! entry, so an executor that restarts mid-run agrees with the others. Every executor applies the same rule to
//! the same table, so all agree without talking.

use crate::table::{TableLookupError, TableView};

/// Why weights were rejected.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum WeightsError {
    /// Not one weight per robot.
    #[error("needs one weight per robot ({robots}), got {got}")]
    WrongCount {
        /// Robots in the table.
        robots: usize,
        /// Weights given.
        got: usize,
    },
    /// A weight that is not a positive finite number.
    #[error("weight {index} must be > 0, got {value}")]
    NotPositive {
        /// Which weight.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// Text that is not a number.
    #[error("weight {index} is not a number: {text:?}")]
    NotANumber {
        /// Which weight.
        index: usize,
        /// The text.
        text: String,
    },
}

/// Checks that `weights` are one positive finite number per robot.
pub(crate) fn check_weights(weights: &[f64], robots: usize) -> Result<(), WeightsError> {
    if weights.len() != robots {
        return Err(WeightsError::WrongCount {
            robots,
            got: weights.len(),
        });
    }
    for (index, &value) in weights.iter().enumerate() {
        if !(value.is_finite() && value > 0.0) {
            return Err(WeightsError::NotPositive { index, value });
        }
    }
    Ok(())
}

/// Parses `1,2,1` into weights (count and sign are checked by [`check_weights`]).
pub(crate) fn parse_weights(text: &str) -> Result<Vec<f64>, WeightsError> {
    text.split(',')
        .enumerate()
        .map(|(index, t)| {
            t.trim().parse::<f64>().map_err(|_| WeightsError::NotANumber {
                index,
                text: t.to_string(),
            })
        })
        .collect()
}

/// The entry of M(state) that minimises Σ βᵢ·Lᵢ, or `None` when the state has
/// no strategy. Allocates nothing.
pub fn select(view: &TableView<'_>, state: u64, weights: &[f64]) -> Result<Option<u64>, TableLookupError> {
    let range = view.entry_range(state)?;
    if view.navigation().is_some() {
        // One strategy per state, chosen when the table was built.
        return Ok((!range.is_empty()).then_some(0));
    }
    let mut best: Option<(f64, u64)> = None;
    for g in range.clone() {
        let sum = view.weighted_loss(g, weights);
        if best.is_none_or(|(b, _)| sum < b - 1e-9 * b.abs().max(1.0)) {
            best = Some((sum, g - range.start));
        }
    }
    Ok(best.map(|(_, e)| e))
}

/// One strategy walked out: its losses and the joint states it visits.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Walk {
    /// Loss vector.
    pub losses: Vec<u32>,
    /// State indices from the start of the walk to the goal.
    pub states: Vec<u64>,
}

/// Walks entry `entry` of M(state) to the goal.
pub(crate) fn walk(view: &TableView<'_>, state: u64, entry: u64) -> Result<Walk, TableLookupError> {
    let g = view.entry_index(state, entry)?;
    let losses = view.entry_losses(g)?;
    // Every stage before the goal state costs some robot a stage (on a
    // roadmap under `time_away` a robot at its goal may step aside for free
    // only while another pays), so a walk has at most sum(losses) stages;
    // with goal sets (free motion) it may add loss-free stages once every
    // robot is inside its goal set, each to another joint state.
    let free_tail = if view.goal_sets().is_some() {
        view.states() as usize
    } else {
        0
    };
    // A strategy never comes back to an entry it has left (each continues
    // towards the goal's), so a walk also has at most as many stages as the
    // table has entries (a navigation function: states), however large the
    // losses a damaged table claims.
    let entries = view.meta().entries.max(view.states()) as usize;
    let limit = (losses.iter().map(|l| *l as usize).sum::<usize>() + 1 + free_tail).min(entries + 1);
    let mut states = vec![state];
    let (mut s, mut e) = (state, entry);
    while let Some((s2, e2)) = view.follow(s, e)? {
        states.push(s2);
        if states.len() > limit {
            return Err(TableLookupError::Corrupt {
                state,
                what: format!("entry {entry} takes more than the {limit} stages its losses allow"),
            });
        }
        (s, e) = (s2, e2);
    }
    Ok(Walk { losses, states })
}

/// Every minimal strategy from `state`, in ascending lexicographic order of losses.
pub fn all_from(view: &TableView<'_>, state: u64) -> Result<Vec<Walk>, TableLookupError> {
    (0..view.entry_count(state)?)
        .map(|e| walk(view, state, e))
        .collect()
}
