//! The model of a run: the case, its catenary with the static state, and its pantographs.

use crate::case::{Case, MAX_PANTOGRAPHS, MAX_STAGES};
use crate::catenary::Catenary;
use crate::dynamics::newmark::Coefficients;
use crate::dynamics::output::{LineGeometry, SectionWire, WireShape};
use crate::pantograph::{ChainState, Pantograph};
use crate::{Error, Result};

/// The model of one case: catenary (with its static state) and pantographs.
pub struct Model {
    pub case: Case,
    pub catenary: Catenary,
    pub pantographs: Vec<Pantograph>,
}

impl Model {
    /// Builds the catenary (shape finding) and the pantographs of a case. The case is
    /// validated first (a case made in code may never have been), so nothing downstream meets
    /// a value outside its physical range. Fails on such a value, on a static configuration
    /// that cannot exist, or on a pantograph whose chain cannot be integrated with the time step.
    pub fn build(case: &Case) -> Result<Model> {
        let pantographs = Model::pantographs_of(case)?;
        let catenary = Catenary::build(case)?;
        Model::check_chains(case, &pantographs)?;
        Ok(Model {
            case: case.clone(),
            catenary,
            pantographs,
        })
    }

    /// The checks of [`Model::build`] that come before the catenary: the case is valid and
    /// has 1 to `MAX_PANTOGRAPHS` pantographs of 1 to `MAX_STAGES` stages; their models.
    pub fn pantographs_of(case: &Case) -> Result<Vec<Pantograph>> {
        case.validate()?;
        let n_pan = case.pantographs.len();
        if n_pan == 0 || n_pan > MAX_PANTOGRAPHS {
            return Err(Error::input(
                "pantograph",
                format!("{n_pan} pantographs; a run carries 1 to {MAX_PANTOGRAPHS}"),
            ));
        }
        if let Some((i, p)) = case
            .pantographs
            .iter()
            .enumerate()
            .find(|(_, p)| p.stages.is_empty() || p.stages.len() > MAX_STAGES)
        {
            return Err(Error::input(
                format!("pantograph[{i}].stages"),
                format!(
                    "{} stages; a pantograph has 1 to {MAX_STAGES}",
                    p.stages.len()
                ),
            ));
        }
        Ok(case
            .pantographs
            .iter()
            .map(|p| Pantograph::new(case, p))
            .collect())
    }

    /// The last check of [`Model::build`]: the chains' effective matrices must be invertible
    /// (fail here, not in the run).
    pub fn check_chains(case: &Case, pantographs: &[Pantograph]) -> Result<()> {
        let coeffs = Coefficients::from_case(&case.integration);
        for p in pantographs {
            ChainState::at_rest(p, &coeffs, 0.0)?;
        }
        Ok(())
    }

    /// Contact points of a run: each head's, one per contact wire it can touch at once (two
    /// per head on a line with overlaps, one otherwise).
    pub fn contact_points(&self) -> usize {
        self.pantographs.len() * self.catenary.wires_at_head()
    }

    /// Catenary DOFs plus pantograph DOFs.
    pub fn dofs(&self) -> usize {
        self.catenary.n_free + self.pantographs.iter().map(|p| p.stages()).sum::<usize>()
    }

    /// Elements: beams of both wires, droppers, support springs (messenger and steady arm).
    pub fn element_count(&self) -> usize {
        let beams = 2 * (self.catenary.n_nodes() - 1);
        let interior_supports = self.catenary.supports.len().saturating_sub(2);
        beams + self.catenary.droppers.len() + 2 * interior_supports
    }

    /// Number of steps of the run.
    pub fn steps(&self) -> u64 {
        let [start, end] = self.case.run_range_m();
        let lead0 = start + self.case.max_offset_m();
        let dx = self.case.speed_mps() * self.case.integration.dt_s;
        ((end - lead0) / dx - 1e-9).ceil().max(1.0) as u64
    }

    /// Static geometry for display.
    pub fn geometry(&self) -> LineGeometry {
        let c = &self.catenary;
        let (cw, mw) = c.static_heights();
        // the stitch wires' indices in `c.wires`, in the order of `stitch_wire_shapes`
        let stitch: Vec<usize> = (0..c.wires.len())
            .filter(|&w| matches!(c.wires[w].role, crate::catenary::WireRole::Stitch { .. }))
            .collect();
        LineGeometry {
            node_x_m: c.node_x_m.clone(),
            contact_wire_z_m: cw,
            messenger_z_m: mw,
            support_x_m: c.supports.iter().map(|s| s.x_m).collect(),
            dropper_node: c.droppers.iter().map(|d| d.node).collect(),
            dropper_top_z_m: c.dropper_top_heights(),
            dropper_section: if c.sections() > 1 {
                c.droppers
                    .iter()
                    .map(|d| c.wires[d.hangs_from].section)
                    .collect()
            } else {
                Vec::new()
            },
            stitch_wires: c
                .stitch_wire_shapes()
                .into_iter()
                .map(|(first_node, z_m)| WireShape { first_node, z_m })
                .collect(),
            stitch_wire_section: if c.sections() > 1 {
                stitch.iter().map(|&w| c.wires[w].section).collect()
            } else {
                Vec::new()
            },
            dropper_stitch_wire: if stitch.is_empty() {
                Vec::new()
            } else {
                c.droppers
                    .iter()
                    .map(|d| stitch.iter().position(|&w| w == d.hangs_from))
                    .collect()
            },
            section_wires: if c.sections() > 1 {
                c.section_wire_shapes()
                    .into_iter()
                    .map(|(w, first_node, z_m)| SectionWire {
                        section: c.wires[w].section,
                        contact_wire: c.wires[w].role == crate::catenary::WireRole::ContactWire,
                        shape: WireShape { first_node, z_m },
                    })
                    .collect()
            } else {
                Vec::new()
            },
            dropper_static_force_n: c.droppers.iter().map(|d| d.static_force_n).collect(),
            analysis_window_m: self.case.analysis_window_m(),
            pantograph_stages: self.pantographs.iter().map(|p| p.stages()).collect(),
            pantograph_stage_names: self
                .pantographs
                .iter()
                .map(|p| p.stage_names.clone())
                .collect(),
        }
    }
}
