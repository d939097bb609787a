//! A person's hand-arm in the equations of motion ([`crate::arm`]): per
//! tool axis the arm's internal masses as states, tied by the source's
//! spring-dampers to the handle (the grip point, or an isolated handle) and
//! to the operator's body. The skin that moves with the handle is part of
//! the tool's inertia: in the extended equations' mass matrix
//! (`super::inertia`), and in the published loop's rigid-body block
//! ([`BodyBlock`]). Shared by the published loop and the extended equations.

use super::inertia::Inertias;
use super::State;
use crate::arm::{HandArm, Network, Node};
use crate::error::ParamError;
use crate::lanes::Real;

/// A person's hand-arm (see [`crate::arm`]): per tool axis a chain
/// handle ─k₁,c₁─ m₁ ─k₂,c₂─ m₂ ─k₃,c₃─ m₃ ─k₄,c₄─ body (the KIT chain
/// without its driving-point mass, which rides on the handle as skin).
/// Written out for the chain, with no branch in the step.
#[derive(Debug, Clone, Copy)]
pub(super) struct ArmLinks<T: Real = f64> {
    pub(super) mass: [[T; 3]; 3],
    /// dt/m of each mass, s/kg.
    pub(super) dt_over_mass: [[T; 3]; 3],
    pub(super) k: [[T; 4]; 3],
    pub(super) c: [[T; 4]; 3],
    /// The push the axial chain carries at rest (every link alike), N.
    pub(super) push: T,
}

/// What a person's hand-arm does at one step: per axis the force of its
/// links on the handle (pushing it back, as the model's spring hand's
/// force does), on the operator's body, and on each internal mass.
#[derive(Debug, Clone, Copy)]
pub(super) struct ArmForces<T: Real> {
    pub(super) hand: [T; 3],
    pub(super) body: [T; 3],
    pub(super) node: [[T; 3]; 3],
}

/// Whether `n` is the chain the equations are written for.
fn is_chain(n: &Network) -> bool {
    use Node::{Ground, Handle, Mass};
    let ends = [
        (Handle, Mass(0)),
        (Mass(0), Mass(1)),
        (Mass(1), Mass(2)),
        (Mass(2), Ground),
    ];
    n.masses == 3 && n.links == 4 && n.links().iter().zip(ends).all(|(l, e)| (l.a, l.b) == e)
}

impl ArmLinks {
    /// The arm of `arm`, its axial chain preloaded by `push` (N, the hand
    /// pushing the tool towards the work) when the push acts.
    pub(super) fn new(arm: &HandArm, push: f64, dt: f64) -> Result<Self, ParamError> {
        let n = &arm.translational;
        if !n.iter().all(is_chain) {
            return Err(ParamError::Invalid {
                field: "operator.hand_arm".into(),
                value: 0.0,
                fix: "the equations hold a hand-arm chain of three internal masses (the KIT chains); this network is another".into(),
            });
        }
        if n[2].preload(push).is_none() {
            return Err(ParamError::Invalid {
                field: "grip.feed_force_n".into(),
                value: push,
                fix: "the operator's hand-arm has no static path along the push to carry it; push with 0 N".into(),
            });
        }
        Ok(ArmLinks {
            mass: n.map(|net| net.mass),
            dt_over_mass: n.map(|net| net.mass.map(|m| dt / m)),
            k: n.map(|net| std::array::from_fn(|j| net.link[j].k)),
            c: n.map(|net| std::array::from_fn(|j| net.link[j].c)),
            push,
        })
    }
}

impl<T: Real> ArmLinks<T> {
    /// The lanes' links, lane `l` from `parts[l]`.
    pub(super) fn gather(parts: &[&ArmLinks]) -> Self {
        let four = |f: &dyn Fn(&ArmLinks, usize, usize) -> f64| -> [[T; 4]; 3] {
            std::array::from_fn(|k| std::array::from_fn(|j| T::from_fn(|l| f(parts[l], k, j))))
        };
        let three = |f: &dyn Fn(&ArmLinks, usize, usize) -> f64| -> [[T; 3]; 3] {
            std::array::from_fn(|k| std::array::from_fn(|i| T::from_fn(|l| f(parts[l], k, i))))
        };
        ArmLinks {
            mass: three(&|e, k, i| e.mass[k][i]),
            dt_over_mass: three(&|e, k, i| e.dt_over_mass[k][i]),
            k: four(&|e, k, j| e.k[k][j]),
            c: four(&|e, k, j| e.c[k][j]),
            push: T::from_fn(|l| parts[l].push),
        }
    }

    /// The links' forces for the handle's displacement `xh` and velocity
    /// `vh` per axis (its displacement from rest, as the grip springs'
    /// deflection) and the internal masses' states of `s`. The push is in
    /// every link of the axial chain alike, so it reaches the handle and the
    /// body and cancels on the masses.
    #[inline(always)]
    pub(super) fn forces(&self, s: &State<T>, xh: &[T; 3], vh: &[T; 3]) -> ArmForces<T> {
        let mut out = self.linear_forces(s, xh, vh);
        out.hand[2] += self.push;
        out.body[2] += self.push;
        out
    }

    /// The links' forces without the push: what they add to it as the arm
    /// and the handle move (linear in their states).
    #[inline(always)]
    pub(super) fn linear_forces(&self, s: &State<T>, xh: &[T; 3], vh: &[T; 3]) -> ArmForces<T> {
        let zero = T::zero();
        let mut out = ArmForces {
            hand: [zero; 3],
            body: [zero; 3],
            node: [[zero; 3]; 3],
        };
        for a in 0..3 {
            let (x, v, k, c) = (&s.arm_x[a], &s.arm_v[a], &self.k[a], &self.c[a]);
            let f1 = k[0] * (xh[a] - x[0]) + c[0] * (vh[a] - v[0]);
            let f2 = k[1] * (x[0] - x[1]) + c[1] * (v[0] - v[1]);
            let f3 = k[2] * (x[1] - x[2]) + c[2] * (v[1] - v[2]);
            let f4 = k[3] * x[2] + c[3] * v[2];
            out.node[a] = [f1 - f2, f2 - f3, f3 - f4];
            out.hand[a] = f1;
            out.body[a] = f4;
        }
        out
    }

    /// One step of the internal masses under `f`: explicit Euler
    /// (displacements with the step's starting velocities) or, `SEMI`,
    /// velocities first.
    #[inline(always)]
    pub(super) fn advance<const SEMI: bool>(&self, s: &mut State<T>, f: &ArmForces<T>, dt: f64) {
        for k in 0..3 {
            for i in 0..3 {
                let v0 = s.arm_v[k][i];
                s.arm_v[k][i] += f.node[k][i] * self.dt_over_mass[k][i];
                let v = if SEMI { s.arm_v[k][i] } else { v0 };
                s.arm_x[k][i] += v * dt;
            }
        }
    }

    /// The arm's axial momentum, kg m/s.
    #[inline(always)]
    pub(super) fn axial_momentum(&self, s: &State<T>) -> T {
        self.mass[2][0] * s.arm_v[2][0] + self.mass[2][1] * s.arm_v[2][1] + self.mass[2][2] * s.arm_v[2][2]
    }
}

/// The published loop's rigid body with a person's skin on its grip point
/// (the grip at the CG's height, `grip.vertical_m` = 0: the published loop
/// holds a person only then). The skin's kinetic energy ½Σ m_s,k (G_k u)²
/// with the published force arms (`super::inertia`) couples only the x
/// translation with the yaw (the skin sits l_g,h behind the CG; the hand's
/// transverse force has no yaw arm, so the yaw row is the tool's own) and
/// the y translation with the pitch:
///
/// ```text
/// a_yaw = τ_yaw / J_z                     a_roll = τ_roll / J_cg
/// a_x = (F_x + m_sx·l_g,h·a_yaw) / (m + m_sx)
/// a_z = F_z / (m + m_sz)
/// [m + m_sy, m_sy·l_g,h; m_sy·l_g,h, J_y + m_sy·l_g,h²]·[a_y, a_pitch] = [F_y, τ_pitch]
/// ```
///
/// The rates returned are the housing's momentum rates (m·a, J·α), the
/// states of the published loop.
#[derive(Debug, Clone, Copy)]
pub(super) struct BodyBlock<T: Real = f64> {
    /// m/(m + m_sx), m_sx·l_g,h/J_z, m/(m + m_sz): the x and z rates.
    rx: T,
    x_yaw: T,
    rz: T,
    /// The y–pitch block's inverse, its rows times m and J_y: the y and pitch rates.
    yp: [T; 4],
    pub(super) skin: [T; 3],
}

impl BodyBlock {
    pub(super) fn new(i: &Inertias) -> Result<Self, ParamError> {
        let [sx, sy, sz] = i.skin_mass.unwrap_or([0.0; 3]);
        let l = i.lg_h;
        if i.lg_v != 0.0 {
            return Err(ParamError::Invalid {
                field: "grip.vertical_m".into(),
                value: i.lg_v,
                fix: "the published loop holds a person with the grip at the CG's height; the extended equations hold the others".into(),
            });
        }
        let (a, b, d) = (i.m_cg + sy, sy * l, i.j_pitch + sy * l * l);
        let det = a * d - b * b;
        let (m, j) = (i.m_cg, i.j_pitch);
        Ok(BodyBlock {
            rx: m / (m + sx),
            x_yaw: sx * l / i.j_yaw,
            rz: m / (m + sz),
            yp: [m * d / det, -m * b / det, -j * b / det, j * a / det],
            skin: [sx, sy, sz],
        })
    }

    /// Gathers lanes.
    pub(super) fn gather<T: Real>(parts: &[&BodyBlock]) -> BodyBlock<T> {
        let g = |f: &dyn Fn(&BodyBlock) -> f64| T::from_fn(|l| f(parts[l]));
        BodyBlock {
            rx: g(&|b| b.rx),
            x_yaw: g(&|b| b.x_yaw),
            rz: g(&|b| b.rz),
            yp: std::array::from_fn(|k| g(&|b| b.yp[k])),
            skin: std::array::from_fn(|k| g(&|b| b.skin[k])),
        }
    }
}

impl<T: Real> BodyBlock<T> {
    /// The housing's momentum rates (x, y, z, roll, pitch, yaw: the states'
    /// rates of the published loop) from the generalised forces on the
    /// body, the skin's inertia taken into account.
    #[inline(always)]
    pub(super) fn rates(&self, q: [T; 6]) -> [T; 6] {
        let [fx, fy, fz, roll, pitch, yaw] = q;
        [
            (fx + self.x_yaw * yaw) * self.rx,
            self.yp[0] * fy + self.yp[1] * pitch,
            fz * self.rz,
            roll,
            self.yp[2] * fy + self.yp[3] * pitch,
            yaw,
        ]
    }
}

/// A person in the published loop: the arm's links and the rigid body with
/// the skin on its grip point.
#[derive(Debug, Clone, Copy)]
pub(super) struct PublishedArm<T: Real = f64> {
    pub(super) links: ArmLinks<T>,
    pub(super) body: BodyBlock<T>,
}
