//! Exact elimination of the constraints: rigid links, hinges and restraints (master–slave).
//!
//! Every DOF of the model is written as a combination of the independent DOFs q: u = T q.
//! The free DOFs of the nodes that are no slave come first, six per node less the restrained
//! ones, then one rotation φ per hinge. A slave row is the master's rows through the rigid arm
//! d = x_s − x_m, u_s = u_m − skew(d) θ_m, θ_s = θ_m (+ a φ for a hinge, Fig. 2), so chains of
//! slaves resolve recursively. The reduced matrices are K_r = Tᵀ K T + Σ k_h e_φ e_φᵀ and
//! M_r = Tᵀ M T; the elimination is exact (no penalty, no Lagrange multipliers).

use nalgebra::Vector3;

use super::assembly::assemble;
use super::beam::skew;
use super::sparse::{Csr, Triplets};
use super::{Model, NODE_DOFS};
use crate::CoreError;

type SparseRow = Vec<(usize, f64)>;

/// The constraint transformation u = T q of a model.
#[derive(Debug, Clone)]
pub struct Reduction {
    /// T, n_dofs x n_reduced.
    pub t: Csr,
    /// Reduced index of each hinge's rotation φ.
    pub hinge_dofs: Vec<usize>,
    /// Reduced index of each (node, DOF) that is independent, `None` for slave or restrained DOFs.
    pub independent: Vec<Option<usize>>,
}

#[derive(Clone, Copy)]
enum Master {
    Link(usize),
    Hinge(usize),
}

fn invalid(reason: String) -> CoreError {
    CoreError::Invalid { what: "structural model", reason }
}

/// Add `scale * row` into `acc`, keeping `acc` sorted by column.
fn axpy(acc: &mut SparseRow, scale: f64, row: &SparseRow) {
    if scale == 0.0 {
        return;
    }
    for &(c, v) in row {
        match acc.binary_search_by_key(&c, |e| e.0) {
            Ok(k) => acc[k].1 += scale * v,
            Err(k) => acc.insert(k, (c, scale * v)),
        }
    }
}

impl Reduction {
    /// Build T for `model`. Fails on a node that is a slave twice, a restrained slave, or a cycle.
    pub fn new(model: &Model) -> Result<Self, CoreError> {
        model.validate()?;
        let n_nodes = model.nodes.len();
        let mut master: Vec<Option<Master>> = vec![None; n_nodes];
        let slaves = model
            .rigid_links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.slave, l.master, Master::Link(i), "rigid link", i))
            .chain(model.hinges.iter().enumerate().map(|(i, h)| (h.slave, h.master, Master::Hinge(i), "hinge", i)));
        for (slave, of, kind, what, i) in slaves {
            if slave == of {
                return Err(invalid(format!("{what} {i}: master and slave are the same node {slave}")));
            }
            if master[slave].is_some() {
                return Err(invalid(format!("{what} {i}: node {slave} is already the slave of another constraint")));
            }
            master[slave] = Some(kind);
        }
        let mut fixed = vec![[false; 6]; n_nodes];
        for (i, r) in model.restraints.iter().enumerate() {
            if master[r.node].is_some() {
                return Err(invalid(format!("restraint {i}: node {} is a constraint slave; restrain its master", r.node)));
            }
            for (f, &d) in fixed[r.node].iter_mut().zip(r.dofs.iter()) {
                *f |= d;
            }
        }
        let mut independent = vec![None; model.n_dofs()];
        let mut n_red = 0;
        for node in 0..n_nodes {
            if master[node].is_none() {
                for k in 0..NODE_DOFS {
                    if !fixed[node][k] {
                        independent[NODE_DOFS * node + k] = Some(n_red);
                        n_red += 1;
                    }
                }
            }
        }
        let hinge_dofs: Vec<usize> = (0..model.hinges.len()).map(|h| n_red + h).collect();
        n_red += model.hinges.len();

        let mut rows: Vec<Option<[SparseRow; 6]>> = vec![None; n_nodes];
        let mut visiting = vec![false; n_nodes];
        for node in 0..n_nodes {
            resolve(model, &master, &independent, &hinge_dofs, node, &mut rows, &mut visiting)?;
        }
        let mut t = Triplets::new(model.n_dofs(), n_red);
        for (node, node_rows) in rows.iter().enumerate() {
            for (k, row) in node_rows.as_ref().expect("every node resolved").iter().enumerate() {
                for &(c, v) in row {
                    t.push(NODE_DOFS * node + k, c, v);
                }
            }
        }
        Ok(Self { t: t.to_csr(), hinge_dofs, independent })
    }

    /// Number of independent DOFs.
    pub fn n_reduced(&self) -> usize {
        self.t.ncols
    }

    /// Tᵀ A T for a square matrix A over all DOFs.
    pub fn reduce(&self, a: &Csr) -> Csr {
        self.reduce_plus_diagonal(a, &[])
    }

    /// Tᵀ A T + Σ v e_d e_dᵀ over the (reduced DOF d, value v) pairs of `diagonal`.
    pub fn reduce_plus_diagonal(&self, a: &Csr, diagonal: &[(usize, f64)]) -> Csr {
        let n = self.n_reduced();
        let mut out = Triplets::new(n, n);
        for &(d, v) in diagonal {
            out.push(d, d, v);
        }
        for i in 0..a.nrows {
            for (j, v) in a.row(i) {
                for (p, tp) in self.t.row(i) {
                    for (q, tq) in self.t.row(j) {
                        out.push(p, q, v * tp * tq);
                    }
                }
            }
        }
        out.to_csr()
    }
}

fn resolve(
    model: &Model,
    master: &[Option<Master>],
    independent: &[Option<usize>],
    hinge_dofs: &[usize],
    node: usize,
    rows: &mut Vec<Option<[SparseRow; 6]>>,
    visiting: &mut Vec<bool>,
) -> Result<(), CoreError> {
    if rows[node].is_some() {
        return Ok(());
    }
    let Some(kind) = master[node] else {
        rows[node] = Some(std::array::from_fn(|k| independent[NODE_DOFS * node + k].map(|c| vec![(c, 1.0)]).unwrap_or_default()));
        return Ok(());
    };
    if visiting[node] {
        return Err(invalid(format!("node {node}: the rigid links and hinges form a closed loop")));
    }
    visiting[node] = true;
    let (m, hinge) = match kind {
        Master::Link(i) => (model.rigid_links[i].master, None),
        Master::Hinge(i) => (model.hinges[i].master, Some(i)),
    };
    resolve(model, master, independent, hinge_dofs, m, rows, visiting)?;
    let parent = rows[m].clone().expect("master resolved");
    let d = Vector3::from(model.nodes[node]) - Vector3::from(model.nodes[m]);
    let arm = skew(&d);
    let mut own: [SparseRow; 6] = Default::default();
    for i in 0..3 {
        axpy(&mut own[i], 1.0, &parent[i]);
        for j in 0..3 {
            axpy(&mut own[i], -arm[(i, j)], &parent[3 + j]);
        }
        axpy(&mut own[3 + i], 1.0, &parent[3 + i]);
    }
    if let Some(h) = hinge {
        let a = Vector3::from(model.hinges[h].axis).normalize();
        for i in 0..3 {
            axpy(&mut own[3 + i], a[i], &vec![(hinge_dofs[h], 1.0)]);
        }
    }
    visiting[node] = false;
    rows[node] = Some(own);
    Ok(())
}

/// The reduced system of Eq. (5)'s structural part: (T, K_r, M_r), hinge springs included.
pub fn reduced_system(model: &Model) -> Result<(Reduction, Csr, Csr), CoreError> {
    let (k, m) = assemble(model)?;
    let reduction = Reduction::new(model)?;
    let hinge_springs: Vec<(usize, f64)> = reduction.hinge_dofs.iter().zip(&model.hinges).map(|(&d, h)| (d, h.stiffness)).collect();
    let k_r = reduction.reduce_plus_diagonal(&k, &hinge_springs);
    let m_r = reduction.reduce(&m);
    Ok((reduction, k_r, m_r))
}
