//! The operator's hand-arm system at the grip: a lumped driving-point model
//! with mass from the literature for each basicentric direction, set by the
//! operator's grip and push forces and a subject factor.
//!
//! # Source
//!
//! The force-dependent four-mass chains of the KIT IPEK subject study
//! (Karlsruhe Institute of Technology, IPEK Institute of Product
//! Engineering): public repository `carispen/IPEK_Mechanical_Impedance_Viewer`,
//! coefficient files `data/model_{TX,TY,TZ,RX,RY,RZ}.json` at commit
//! d93a276824186e16fb79dfee9651abc7594a24b4 (the same numbers as its
//! `data/{m,d,k}_beta_Matrix_*.json` at d0f442d2, which its viewer loads),
//! model code `js/model.js` and `js/app.js` at 2871f700; formal record KIT
//! RADAR4KIT 1000185357, doi:10.35097/r7uckpr276vanaua. Each parameter of a
//! direction is p = max(1e-9, β0 + β1·Fg + β2·Fp + β3·Fg·Fp) with the grip
//! force Fg and the push force Fp in N ([`KitChain`]); the chain is
//!
//! ```text
//! handle ═ m1 ─k1,d1─ m2 ─k2,d2─ m3 ─k3,d3─ m4 ─k4,d4─ body (ground)
//! ```
//!
//! with the driving force on m1. Translational sets TX, TY, TZ (kg, N/m,
//! N s/m; impedance N s/m) and rotational sets RX, RY, RZ (kg m², N m/rad,
//! N m s/rad), about the basicentric axes.
//!
//! The ranges the forces may take are those the chains were fitted over,
//! all three directions at once ([`GRIP_FORCE_N`], [`PUSH_FORCE_N`]); the
//! subject factor scales every mass, stiffness and damping of an operator
//! alike (so |Z| scales by it and no natural frequency moves), bounded by
//! the spread between subjects ([`SUBJECT_FACTOR`]).
//!
//! # How it enters the tool model
//!
//! - m1 (skin and tissue under the palm: it moves with the handle) rides on
//!   the handle: it is added to the tool's mass at the grip point, per
//!   direction (`model::inertia`), or to the isolated handle's;
//! - m2, m3, m4 (the arm's internal masses) are states of the model, each
//!   with its displacement and velocity along the direction;
//! - the last spring-damper ties the arm to the operator's body, fixed;
//! - the push is a mean force: along zh the chain is preloaded by it at rest
//!   ([`Network::preload`]), so the hand pushes the tool with exactly the
//!   push force at rest and, as long as the tool's mean position stays put,
//!   in the mean;
//! - the torsional grip restraint about each axis is the rotational chain
//!   of that axis reduced to a spring-damper to the body ([`Torsion`]): the
//!   one that fits its impedance over 10–100 Hz, where the rotational sets
//!   were measured. (The chains themselves cannot be stepped: some of their
//!   masses are clamped to 1e-9 kg m².)
//!
//! # What the source covers, and what it does not
//!
//! - Forces: the ranges are the intersection of each direction's grip and
//!   push forces as sampled from the measured rows, not a check of the
//!   fits' joint design; a corner of the box may lie outside what some
//!   direction measured there, and the bilinear fit extrapolates. The grips
//!   of 70–95 N are stronger than ISO 10068's conditions (25–50 N): the yh
//!   fit was measured at 70 and 110 N only.
//! - Frequency: TX and TZ were measured over 10–500 Hz; TY and the
//!   rotational sets over 10–100 Hz, so above 100 Hz they extrapolate.
//! - The subject factor's σ comes from the zh records; it is applied to
//!   every direction alike, an assumption. A subject like the KIT study's
//!   softest (×0.37) lies outside its bounds.
//! - Nothing below 10 Hz: the chains do not carry the tool's steady loads
//!   (the mean reaction torque, the weight). The postural [`Hold`] does, after
//!   Lin, Radwin & Richard's operator model (see there), beside the chains
//!   and without changing their impedance in their band by more than 2 %.
//!
//! # Axes
//!
//! ISO 5349-1 / ISO 10068 basicentric axes: xh normal to the palm, yh along
//! the handle, zh along the forearm and the third metacarpal. A pistol-grip
//! tool held with the handle upright and the forearm in line with the
//! spindle maps its transverse x onto xh, its vertical y (the handle) onto
//! yh and its longitudinal z (the spindle, the push direction) onto zh
//! ([`BASICENTRIC`]).
//!
//! Everything here is pure: no I/O, no threads.

use nalgebra::{Complex, SMatrix, SVector};
use std::f64::consts::PI;

/// A basicentric axis of the hand (ISO 5349-1, ISO 10068).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Basicentric {
    /// Normal to the palm.
    Xh,
    /// Along the handle.
    Yh,
    /// Along the forearm (the push direction).
    Zh,
}

impl Basicentric {
    pub fn name(self) -> &'static str {
        match self {
            Basicentric::Xh => "xh",
            Basicentric::Yh => "yh",
            Basicentric::Zh => "zh",
        }
    }

    /// The frequencies this direction's translational chain was measured
    /// and fitted over, Hz: TX and TZ 10–500, TY 10–100 (the KIT sets; see
    /// the module doc). Outside it the chain extrapolates its fit.
    pub fn measured_hz(self) -> (f64, f64) {
        match self {
            Basicentric::Xh | Basicentric::Zh => (10.0, 500.0),
            Basicentric::Yh => (10.0, 100.0),
        }
    }
}

/// The basicentric axis of each of the tool's axes x, y, z (transverse,
/// vertical along the handle, longitudinal along the spindle): a pistol grip
/// held upright with the forearm in line with the spindle.
pub const BASICENTRIC: [Basicentric; 3] = [Basicentric::Xh, Basicentric::Yh, Basicentric::Zh];

/// Grip forces the KIT chains were fitted over in all three directions, N:
/// xh 25–95, yh 70–110, zh 30–135 (the target forces of the measured rows
/// of `data/T?/S*.json`, sampled), so 70–95 for all three.
pub const GRIP_FORCE_N: (f64, f64) = (70.0, 95.0);
/// Push forces the chains were fitted over in all three directions, N:
/// xh 30–100, yh 25–65, zh 30–100, so 30–65 for all three.
pub const PUSH_FORCE_N: (f64, f64) = (30.0, 65.0);
/// The subject factor's bounds, -: the central 95 % (exp(±2σ)) of a
/// log-normal population whose σ of ln is the spread between the subjects
/// of the KIT study at equal forces: its zh records (measured records of
/// KIT RADAR4KIT doi:10.35097/r7uckpr276vanaua, 10 subjects; the
/// coefficient of variation of |Z| with the force effect removed is 0.24 at
/// 40 Hz, 0.34 at 85 Hz, 0.31 at 125 Hz and 0.20–0.24 at 200–500 Hz, as
/// `shared/reference/hand-arm-literature.md` derives them from the records),
/// so σ = 0.3 ([`SUBJECT_SIGMA_LN`]). The same subjects span ×0.37–×1.76 of
/// the model: one of ten lies below the lower bound, none above the upper.
pub const SUBJECT_FACTOR: (f64, f64) = (0.548_811_636_094_026_4, 1.822_118_800_390_508_6);
/// σ of ln(subject factor) of the population, -.
pub const SUBJECT_SIGMA_LN: f64 = 0.3;
/// The grip force of an operator who is not given one, N: inside every
/// fit's range (ISO 10819's reference hand-tool coupling grips with 30 N,
/// below the yh fit's range).
pub const DEFAULT_GRIP_FORCE_N: f64 = 80.0;

/// One-third-octave centres at which hand-arm impedance is tabulated
/// (ISO 10068: 10–500 Hz), Hz.
pub fn impedance_bands_hz() -> &'static [f64] {
    &crate::metrics::bands::NOMINAL_HZ[2..20]
}

/// Most internal masses of a direction.
pub const MAX_MASSES: usize = 3;
/// Most links of a direction.
pub const MAX_LINKS: usize = 5;

/// An end of a link: the handle (the driving point), the operator's body
/// (ground) or one of the internal masses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Node {
    Handle,
    Ground,
    Mass(usize),
}

/// A spring-damper between two nodes. Its force `f = k·(x_a − x_b) + c·(v_a
/// − v_b) + preload` pushes `a` back (−f) and `b` on (+f); a link with the
/// handle has it as `a`, a link with the body has it as `b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    pub a: Node,
    pub b: Node,
    /// Stiffness, N/m (N m/rad).
    pub k: f64,
    /// Damping, N s/m (N m s/rad).
    pub c: f64,
}

/// Which nodes each link joins: what changes the control flow of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Topology {
    pub masses: usize,
    pub links: usize,
    pub ends: [(Node, Node); MAX_LINKS],
}

/// One direction of a hand-arm model: a linear mass-spring-damper network
/// between the handle and the operator's body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Network {
    /// Mass that moves with the handle, kg (kg m²).
    pub skin: f64,
    /// Internal masses, kg (kg m²); the first `masses` are used.
    pub mass: [f64; MAX_MASSES],
    pub masses: usize,
    /// Links; the first `links` are used.
    pub link: [Link; MAX_LINKS],
    pub links: usize,
}

type Cmat = SMatrix<Complex<f64>, MAX_MASSES, MAX_MASSES>;
type Cvec = SVector<Complex<f64>, MAX_MASSES>;

impl Network {
    /// The links in use.
    pub fn links(&self) -> &[Link] {
        &self.link[..self.links]
    }

    /// Its topology.
    pub fn topology(&self) -> Topology {
        let mut ends = [(Node::Ground, Node::Ground); MAX_LINKS];
        for (e, l) in ends.iter_mut().zip(self.links()) {
            *e = (l.a, l.b);
        }
        Topology {
            masses: self.masses,
            links: self.links,
            ends,
        }
    }

    /// Every mass, stiffness and damping times `factor` (the impedance
    /// scales by it, the natural frequencies stay).
    pub fn scaled(&self, factor: f64) -> Network {
        let mut n = *self;
        n.skin *= factor;
        for m in &mut n.mass {
            *m *= factor;
        }
        for l in &mut n.link {
            l.k *= factor;
            l.c *= factor;
        }
        n
    }

    /// The internal displacements (complex amplitudes) when the handle
    /// moves with amplitude `x` at `omega` (rad/s) and the body stays put.
    fn internal_response(&self, omega: f64, x: Complex<f64>) -> Cvec {
        let n = self.masses;
        let mut a = Cmat::zeros();
        let mut rhs = Cvec::zeros();
        for i in n..MAX_MASSES {
            a[(i, i)] = Complex::new(1.0, 0.0);
        }
        for i in 0..n {
            a[(i, i)] -= Complex::new(omega * omega * self.mass[i], 0.0);
        }
        for l in self.links() {
            let z = Complex::new(l.k, omega * l.c);
            match (l.a, l.b) {
                (Node::Mass(i), Node::Mass(j)) => {
                    a[(i, i)] += z;
                    a[(j, j)] += z;
                    a[(i, j)] -= z;
                    a[(j, i)] -= z;
                }
                (Node::Handle, Node::Mass(i)) | (Node::Mass(i), Node::Handle) => {
                    a[(i, i)] += z;
                    rhs[i] += z * x;
                }
                (Node::Mass(i), Node::Ground) | (Node::Ground, Node::Mass(i)) => a[(i, i)] += z,
                _ => {}
            }
        }
        a.lu().solve(&rhs).unwrap_or_else(Cvec::zeros)
    }

    /// The force the handle needs to move with amplitude `x` at `omega`,
    /// given the internal response `u` (the hand's reaction, with the skin's inertia).
    fn handle_force(&self, omega: f64, x: Complex<f64>, u: &Cvec) -> Complex<f64> {
        let mut f = Complex::new(-omega * omega * self.skin, 0.0) * x;
        for l in self.links() {
            let z = Complex::new(l.k, omega * l.c);
            match (l.a, l.b) {
                (Node::Handle, Node::Mass(i)) => f += z * (x - u[i]),
                (Node::Handle, Node::Ground) => f += z * x,
                _ => {}
            }
        }
        f
    }

    /// The driving-point mechanical impedance Z = F/v at `f_hz`, N s/m (N m s/rad).
    pub fn impedance(&self, f_hz: f64) -> Complex<f64> {
        let omega = 2.0 * PI * f_hz;
        // unit velocity: displacement 1/(jω)
        let x = Complex::new(0.0, -1.0 / omega);
        let u = self.internal_response(omega, x);
        self.handle_force(omega, x, &u)
    }

    /// The static stiffness at the handle (the body fixed), N/m (N m/rad).
    pub fn static_stiffness(&self) -> f64 {
        let x = Complex::new(1.0, 0.0);
        let u = self.internal_response(0.0, x);
        self.handle_force(0.0, x, &u).re
    }

    /// The link forces at rest when the handle pushes the body with `force`
    /// (N): each link's static share; `None` when the network has no static
    /// path to the body to carry it (and `force` is not zero).
    pub fn preload(&self, force: f64) -> Option<[f64; MAX_LINKS]> {
        let mut out = [0.0; MAX_LINKS];
        if force == 0.0 {
            return Some(out);
        }
        let k_s = self.static_stiffness();
        // a static path at least as stiff as a millimetre per kilonewton… of
        // the body: anything softer would let the tool creep away
        if k_s.is_nan() || k_s <= MIN_STATIC_STIFFNESS {
            return None;
        }
        let x = Complex::new(force / k_s, 0.0);
        let u = self.internal_response(0.0, x);
        let disp = |n: Node| match n {
            Node::Handle => x.re,
            Node::Ground => 0.0,
            Node::Mass(i) => u[i].re,
        };
        for (o, l) in out.iter_mut().zip(self.links()) {
            *o = l.k * (disp(l.a) - disp(l.b));
        }
        Some(out)
    }

    /// An upper bound of the network's fastest mode with the handle held,
    /// rad/s: the largest √(Σk/m) over its internal masses (Gershgorin: a
    /// link between two masses counts twice in each row).
    pub fn stiffest_mode(&self) -> f64 {
        self.per_mass(|l| l.k).sqrt()
    }

    /// The fastest decay of the network's damping, 1/s: the largest Σc/m
    /// over its internal masses (counted as in [`Network::stiffest_mode`]).
    pub fn fastest_decay(&self) -> f64 {
        self.per_mass(|l| l.c)
    }

    /// The largest Σ value(link)/m over the internal masses, the links
    /// between two masses counted twice.
    fn per_mass(&self, value: impl Fn(&Link) -> f64) -> f64 {
        let mut out: f64 = 0.0;
        for i in 0..self.masses {
            let mut sum = 0.0;
            for l in self.links() {
                let here = |n: Node| n == Node::Mass(i);
                if here(l.a) || here(l.b) {
                    let both = matches!((l.a, l.b), (Node::Mass(_), Node::Mass(_)));
                    sum += if both { 2.0 } else { 1.0 } * value(l);
                }
            }
            out = out.max(sum / self.mass[i]);
        }
        out
    }
}

/// Lower bound of a static path that can carry a push, N/m.
const MIN_STATIC_STIFFNESS: f64 = 1.0;

/// The coefficients of one KIT chain: rows m1..m4, d1..d4, k1..k4, each
/// [β0, β1 (·Fg), β2 (·Fp), β3 (·Fg·Fp)].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KitChain {
    pub name: &'static str,
    pub m: [[f64; 4]; 4],
    pub d: [[f64; 4]; 4],
    pub k: [[f64; 4]; 4],
}

/// The model code's lower clamp of every parameter (`clampPositive`, 1e-9).
pub const KIT_CLAMP: f64 = 1e-9;

impl KitChain {
    /// The four values of `rows` at grip `fg` and push `fp` (N), clamped as the source clamps them.
    pub fn eval(rows: &[[f64; 4]; 4], fg: f64, fp: f64) -> [f64; 4] {
        rows.map(|b| (b[0] + b[1] * fg + b[2] * fp + b[3] * fg * fp).max(KIT_CLAMP))
    }

    /// The chain at grip `fg` and push `fp` (N): m1 on the handle, m2..m4
    /// internal, k1/d1 from the handle to m2, …, k4/d4 from m4 to the body.
    pub fn network(&self, fg: f64, fp: f64) -> Network {
        let m = Self::eval(&self.m, fg, fp);
        let d = Self::eval(&self.d, fg, fp);
        let k = Self::eval(&self.k, fg, fp);
        let node = [Node::Handle, Node::Mass(0), Node::Mass(1), Node::Mass(2), Node::Ground];
        let dummy = Link {
            a: Node::Ground,
            b: Node::Ground,
            k: 0.0,
            c: 0.0,
        };
        let mut link = [dummy; MAX_LINKS];
        for j in 0..4 {
            link[j] = Link {
                a: node[j],
                b: node[j + 1],
                k: k[j],
                c: d[j],
            };
        }
        Network {
            skin: m[0],
            mass: [m[1], m[2], m[3]],
            masses: 3,
            link,
            links: 4,
        }
    }
}

/// KIT translational xh (`data/model_TX.json` @ d93a2768).
// the source's digits, verbatim (its JSON carries 17 significant digits)
#[allow(clippy::excessive_precision)]
pub const KIT_TX: KitChain = KitChain {
    name: "TX",
    m: [
        [
            0.0020751115436501463,
            2.0541359430853712E-6,
            -2.5991048720179488E-5,
            1.7891439093483746E-8,
        ],
        [
            0.044172346976466541,
            0.00069720697715143628,
            1.4045073778796249E-5,
            4.9438285657606493E-7,
        ],
        [
            0.14971879059288626,
            0.00028009095710816056,
            9.7858340475224549E-5,
            -1.9237645391282797E-6,
        ],
        [
            0.22984474683898148,
            -0.00026772572113691176,
            0.00093715301989540252,
            -7.5942737465803604E-6,
        ],
    ],
    d: [
        [
            242.44280156900351,
            1.7137409072345677,
            0.010812517567375708,
            1.887700339147705E-6,
        ],
        [
            45.276856775697382,
            2.70196387329345,
            0.22781305205772331,
            -1.3485008816981313E-5,
        ],
        [
            41.28381577311054,
            -0.19192508177448339,
            0.20014344111063276,
            -0.00079340472361649566,
        ],
        [
            22.981327082058097,
            -0.028181466729266962,
            -0.18856536185029582,
            0.00053377412981661372,
        ],
    ],
    k: [
        [
            279649.34644250065,
            219.37646438526983,
            2396.0192200787733,
            -9.4675613597344768,
        ],
        [
            61447.368947932315,
            -0.00046015489601885341,
            577.60050821053142,
            -4.3551050471071939E-5,
        ],
        [
            3930.8331534268136,
            94.165170849872311,
            -26.668204112318914,
            0.24800937834890777,
        ],
        [
            252.57192457271773,
            1.3381263794036067,
            11.648700529831013,
            -0.0020603277419394715,
        ],
    ],
};

/// KIT translational yh (`data/model_TY.json` @ d93a2768). Its fit clamps
/// k1 and k4 (no static path) and puts m4 at ≈ 650 kg (the body, in
/// effect); its data stop at 100 Hz.
// the source's digits, verbatim (its JSON carries 17 significant digits)
#[allow(clippy::excessive_precision)]
pub const KIT_TY: KitChain = KitChain {
    name: "TY",
    m: [
        [
            0.013914271385874427,
            0.00015173889972957012,
            0.00088781841294439739,
            -8.8074263727848947E-6,
        ],
        [
            0.00037603457370900486,
            3.8413825292289032E-7,
            2.9491100940524371E-5,
            -1.9664916131002345E-8,
        ],
        [
            0.53583467042910238,
            0.00072033772880810971,
            -6.8914077466460314E-5,
            -3.1147490174340483E-7,
        ],
        [
            634.615710643212,
            0.72731280223767625,
            -0.020088165711587874,
            -0.00034731286409176067,
        ],
    ],
    d: [
        [
            99.760134572664739,
            1.8666809561824442,
            2.3835891373978475,
            -0.017206741207510392,
        ],
        [
            16.313048515440851,
            0.22058066508962196,
            1.6180339461045865,
            -0.00027685879074864072,
        ],
        [
            20.536182909910313,
            -0.055044897481275369,
            -0.087566479668270081,
            3.3369449932905629E-5,
        ],
        [
            8.3139441784310844,
            -0.032682629125944586,
            -0.059617045996430654,
            0.00025394473506729347,
        ],
    ],
    k: [
        [
            41618.876522717335,
            98.368687904354886,
            -1052.8025090189294,
            -8.736608457071906,
        ],
        [
            -2.2533274477867176,
            130.47734561705502,
            1031.9631890126,
            -1.8751067700314872,
        ],
        [
            4.1404624853682535,
            3.3804001880470422,
            20.522281772161964,
            -0.0007178092358671146,
        ],
        [
            230.31288917194814,
            1.5623340528625629,
            4.9412313818529379,
            -21.870301113014751,
        ],
    ],
};

/// KIT translational zh (`data/model_TZ.json` @ d93a2768).
// the source's digits, verbatim (its JSON carries 17 significant digits)
#[allow(clippy::excessive_precision)]
pub const KIT_TZ: KitChain = KitChain {
    name: "TZ",
    m: [
        [
            0.00029212539395634358,
            -3.61234263228325E-5,
            -2.1359233521518806E-9,
            8.3603287476161724E-7,
        ],
        [
            0.075776891942479024,
            0.00031208017522783697,
            -0.00019756654768944242,
            9.9802726295698144E-7,
        ],
        [
            0.21659704161699223,
            0.0017558614336506846,
            -0.00092656735406999814,
            2.4445540356957835E-5,
        ],
        [
            0.72531400896848053,
            2.2679376235086296E-5,
            -0.0011829765935594462,
            2.2870760736726035E-6,
        ],
    ],
    d: [
        [
            288.09563533151839,
            0.84254085744441787,
            -3.0843373625388848E-10,
            -2.465567702789477E-12,
        ],
        [
            77.035402685771743,
            0.43815171083854232,
            1.0980034573196875,
            -1.0339543710238186E-7,
        ],
        [
            287.12725983633811,
            -0.94647312844910281,
            -3.4085236849343628E-5,
            0.21153101863680751,
        ],
        [
            81.368772815492875,
            -0.24288681061177128,
            0.43248928029388889,
            0.00046094782225238187,
        ],
    ],
    k: [
        [
            21.536024808100084,
            11035.760751335978,
            3624.9285667986919,
            -8.1095786857273927E-5,
        ],
        [
            -11222.935806238562,
            560.56946170704191,
            742.673814994537,
            -2.2918499733219866,
        ],
        [
            70420.589995149829,
            88171.21121284421,
            61590.727131627129,
            -1538.9251534346884,
        ],
        [
            6.3775872423193576,
            20.281586378397382,
            -3.2207254277212582,
            -0.048972411414302912,
        ],
    ],
};

/// KIT rotational about xh (`data/model_RX.json` @ d93a2768), kg m², N m s/rad, N m/rad.
// the source's digits, verbatim (its JSON carries 17 significant digits)
#[allow(clippy::excessive_precision)]
pub const KIT_RX: KitChain = KitChain {
    name: "RX",
    m: [
        [
            2.4181641754415377e-06,
            1.8696125017625516e-06,
            8.488966622928604e-07,
            -1.1345002978301037e-09,
        ],
        [
            0.00046632394937949406,
            2.693256494794899e-07,
            2.305716628628836e-06,
            -1.1224716859910257e-08,
        ],
        [
            0.0002212995957376031,
            2.3093387277717254e-06,
            4.0671332659807447e-07,
            -1.0372072581786012e-09,
        ],
        [
            0.0013904506470070305,
            7.5757643441161975e-06,
            5.025592200124675e-07,
            -1.4392143204684306e-08,
        ],
    ],
    d: [
        [
            0.07608644656093003,
            -0.0005116035855466032,
            0.00028334117462127875,
            -2.874078001821642e-06,
        ],
        [
            0.0036384250682768367,
            0.0015407371617176405,
            0.0012276311359526993,
            -2.0948666807653484e-06,
        ],
        [
            2.077292609401321,
            -1.7692313340652106e-07,
            0.0021172957807881663,
            5.0462954176307945e-05,
        ],
        [
            0.46682063224275777,
            0.0032295297199779064,
            0.0011533310120664354,
            4.815855031393965e-07,
        ],
    ],
    k: [
        [
            25.924747527240804,
            0.546908582929634,
            0.415592877693674,
            -0.00032375194773678624,
        ],
        [
            18.073210944276003,
            1.298761545974063,
            0.6279419171032197,
            -0.0061915450831431604,
        ],
        [
            -248895.63277354577,
            611.4626518492818,
            1104.710272675776,
            -5.672582415343654,
        ],
        [
            9.360375979421486,
            0.8398719892069052,
            0.22280408612349853,
            -0.0028376306662428862,
        ],
    ],
};

/// KIT rotational about yh, the handle's axis (`data/model_RY.json` @
/// d93a2768): the measurements of Schröder, Lindenmann & Matthiesen 2023,
/// Vibration 6(2):375 (13 subjects; grip force governs it).
// the source's digits, verbatim (its JSON carries 17 significant digits)
#[allow(clippy::excessive_precision)]
pub const KIT_RY: KitChain = KitChain {
    name: "RY",
    m: [
        [
            -1.993571459547188e-05,
            3.2023167744480426e-07,
            2.0503121950952707e-08,
            1.9114212853329646e-10,
        ],
        [
            0.00016646467085275102,
            6.635454414818643e-07,
            8.374267225473143e-07,
            -1.0846514651745834e-08,
        ],
        [
            0.0003863285548509029,
            5.8914355303643385e-06,
            5.028687786243377e-06,
            -2.2827834721262492e-08,
        ],
        [
            9.079276415694523e-05,
            -7395.529945748566,
            -3719.2675619672964,
            5.688130370873663e-09,
        ],
    ],
    d: [
        [
            0.02483897160340082,
            0.00013300261059327414,
            0.00032804435670392794,
            -2.8451650040619253e-06,
        ],
        [
            0.020201757531907887,
            0.00013255909554675495,
            8.587813582103972e-05,
            -1.636302327107697e-07,
        ],
        [
            -0.0057977538988577245,
            5.1656777786980785e-05,
            3.681959490005999e-05,
            -5.905972267789857e-07,
        ],
        [
            0.02257776240894945,
            -225611.14459354506,
            -495106.0490352322,
            2.008138368106941e-06,
        ],
    ],
    k: [
        [
            2.8251934924011493,
            0.10061164238685286,
            0.050069580383909185,
            0.00024068968856511458,
        ],
        [
            0.6575459798800969,
            0.02245362034860031,
            0.02054393117078919,
            -0.00013101175488065627,
        ],
        [
            3.1583178736683024e-07,
            6.24192058754419e-10,
            1.209947260397255e-10,
            -0.2338036205493806,
        ],
        [
            28220246.020913783,
            1134067.4930343756,
            83842.5739372246,
            776.4930860126556,
        ],
    ],
};

/// KIT rotational about zh, the forearm's axis (`data/model_RZ.json` @ d93a2768).
// the source's digits, verbatim (its JSON carries 17 significant digits)
#[allow(clippy::excessive_precision)]
pub const KIT_RZ: KitChain = KitChain {
    name: "RZ",
    m: [
        [
            3.8118520036563796e-05,
            5.481066792245585e-07,
            9.984360082237964e-08,
            -2.6413399925625857e-09,
        ],
        [
            0.00019731151407224778,
            -1.7749555545987302e-06,
            -1.3765768643927338e-06,
            1.2553343846112807e-08,
        ],
        [
            0.00029251226107333914,
            1.0512186903215771e-06,
            6.014388176536173e-07,
            -9.114303616821948e-09,
        ],
        [
            0.24893902267507417,
            -0.0006649373161250216,
            -0.10743524548670083,
            0.0001671904765860251,
        ],
    ],
    d: [
        [
            0.1007682662269752,
            -0.00015881622607674922,
            3.7556830837875553e-05,
            9.55060952998743e-07,
        ],
        [
            0.08639466201890068,
            0.002298006825893014,
            0.00296651198055576,
            -2.2410584594413632e-06,
        ],
        [
            0.04029867396877287,
            0.00012142946169711768,
            0.0002755983717626684,
            -1.4943539699530167e-06,
        ],
        [
            0.036919561816652784,
            -705.7312957624755,
            -1234.4540221633958,
            9.721459903730894e-06,
        ],
    ],
    k: [
        [
            -2.859207109726474,
            1.055929393557084,
            0.8101077119035666,
            -0.0030402624855605746,
        ],
        [
            18.176729487016843,
            -0.12200635806705108,
            -0.13680450089352014,
            0.0002170128163453016,
        ],
        [
            2.8209580740050333,
            0.06579472493763291,
            0.060558454814759216,
            -0.0004229350644772468,
        ],
        [
            29543984.217324097,
            1732.0471765184398,
            363096.51245659735,
            -5.292710513327679,
        ],
    ],
};

/// The translational chains along xh, yh, zh.
pub const KIT_TRANSLATIONAL: [KitChain; 3] = [KIT_TX, KIT_TY, KIT_TZ];
/// The rotational chains about xh, yh, zh.
pub const KIT_ROTATIONAL: [KitChain; 3] = [KIT_RX, KIT_RY, KIT_RZ];

/// The translational chain along a basicentric axis.
pub fn kit_translational(b: Basicentric) -> KitChain {
    KIT_TRANSLATIONAL[b as usize]
}

/// The rotational chain about a basicentric axis.
pub fn kit_rotational(b: Basicentric) -> KitChain {
    KIT_ROTATIONAL[b as usize]
}

/// Upper end of the rotational sets' measurements, Hz (10–100 Hz).
pub const ROTATIONAL_MEASURED_HZ: (f64, f64) = (10.0, 100.0);

/// A torsional grip restraint: a spring-damper about one axis to the body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Torsion {
    /// N m/rad.
    pub k: f64,
    /// N m s/rad.
    pub c: f64,
}

impl Torsion {
    /// The rotational chain reduced to the spring-damper whose impedance
    /// c − jk/ω fits the chain's over the one-third-octave centres of its
    /// measured range (10–100 Hz) in least squares: c the mean of Re Z, k =
    /// −Σ(Im Z/ω) / Σ(1/ω²), each at least zero. (The chains' own static
    /// stiffness is no guide: several of their springs are clamped to 1e-9,
    /// which leaves RX and RY none, while in their band they resist like
    /// springs of tens of N m/rad.)
    pub fn of(chain: &Network) -> Torsion {
        let bands: Vec<f64> = impedance_bands_hz()
            .iter()
            .copied()
            .filter(|f| *f >= ROTATIONAL_MEASURED_HZ.0 && *f <= ROTATIONAL_MEASURED_HZ.1)
            .collect();
        let z: Vec<(f64, Complex<f64>)> = bands.iter().map(|f| (2.0 * PI * f, chain.impedance(*f))).collect();
        let c = z.iter().map(|(_, z)| z.re).sum::<f64>() / z.len() as f64;
        let k = -z.iter().map(|(w, z)| z.im / w).sum::<f64>() / z.iter().map(|(w, _)| 1.0 / (w * w)).sum::<f64>();
        Torsion {
            k: k.max(0.0),
            c: c.max(0.0),
        }
    }

    /// Its impedance at `f_hz`, N m s/rad.
    pub fn impedance(&self, f_hz: f64) -> Complex<f64> {
        let omega = 2.0 * PI * f_hz;
        Complex::new(self.c, -self.k / omega)
    }
}

pub use crate::hold::{lin_stiffness, Hold, HOLD_MAX_IMPEDANCE_CHANGE, LIN_INERTIA_KGM2, LIN_STIFFNESS_N_PER_M};

/// An operator's hand-arm system, resolved: the three translational
/// networks (tool x, y, z), the three torsional restraints (about x, y, z)
/// and the postural hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandArm {
    pub translational: [Network; 3],
    pub torsional: [Torsion; 3],
    pub hold: Hold,
}

impl HandArm {
    /// The KIT hand-arm of an operator with grip `fg` and push `fp` (N) and
    /// subject factor `factor`, without a postural hold.
    pub fn kit(fg: f64, fp: f64, factor: f64) -> HandArm {
        HandArm {
            translational: BASICENTRIC.map(|b| kit_translational(b).network(fg, fp).scaled(factor)),
            torsional: BASICENTRIC.map(|b| Torsion::of(&kit_rotational(b).network(fg, fp).scaled(factor))),
            hold: Hold::NONE,
        }
    }

    /// The same with the postural hold `hold`.
    pub fn held(self, hold: Hold) -> HandArm {
        HandArm { hold, ..self }
    }

    /// The driving-point impedance on tool axis `axis` with the hold, N s/m.
    pub fn impedance(&self, axis: usize, f_hz: f64) -> Complex<f64> {
        self.translational[axis].impedance(f_hz) + self.hold.translational_impedance(axis, f_hz)
    }
}

/// The blow rate of the article's test condition, Hz (§1: the impacts
/// repeat at about 42 Hz; §5.2 tunes the motor to it): where a hand's
/// impedance is compared with people's.
pub const BLOW_RATE_HZ: f64 = 42.0;

/// The range of |Z| people present on tool axis `axis` (x, y, z) at `f_hz`,
/// N s/m: the least and the most over the grip and push forces of the
/// chains' range (a 5 × 5 grid, ends included) times the subject factor's
/// bounds (|Z| scales with it).
pub fn human_impedance_range(axis: usize, f_hz: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    let grid = |(a, b): (f64, f64), i: usize| a + (b - a) * i as f64 / 4.0;
    for i in 0..5 {
        for j in 0..5 {
            let n = kit_translational(BASICENTRIC[axis]).network(grid(GRIP_FORCE_N, i), grid(PUSH_FORCE_N, j));
            let z = n.impedance(f_hz).norm();
            lo = lo.min(z);
            hi = hi.max(z);
        }
    }
    (lo * SUBJECT_FACTOR.0, hi * SUBJECT_FACTOR.1)
}

/// The impedance of the article's spring hand on one axis: a massless
/// spring-damper to ground, k = m(2πf_n)², b = 2ζ(2πf_n)m (eq. 1–2), N s/m.
pub fn spring_hand_impedance(tool_mass_kg: f64, f_n_hz: f64, zeta: f64, f_hz: f64) -> Complex<f64> {
    let w_n = 2.0 * PI * f_n_hz;
    let k = tool_mass_kg * w_n * w_n;
    let b = 2.0 * zeta * w_n * tool_mass_kg;
    Complex::new(b, -k / (2.0 * PI * f_hz))
}

/// |Z| and phase (degrees) of a complex impedance.
pub fn modulus_phase(z: Complex<f64>) -> (f64, f64) {
    (z.norm(), z.arg().to_degrees())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The source's own formulation (js/model.js `impedance_mkd`), written
    /// independently: the four masses on a tridiagonal chain, a unit force on
    /// m1, Z = 1/(jω q1), solved by Gaussian elimination with partial pivoting.
    fn kit_reference(chain: &KitChain, fg: f64, fp: f64, factor: f64, f_hz: f64) -> Complex<f64> {
        let m = KitChain::eval(&chain.m, fg, fp).map(|v| v * factor);
        let d = KitChain::eval(&chain.d, fg, fp).map(|v| v * factor);
        let k = KitChain::eval(&chain.k, fg, fp).map(|v| v * factor);
        let w = 2.0 * PI * f_hz;
        let n = 4;
        let mut a = [[Complex::new(0.0, 0.0); 4]; 4];
        for i in 0..n {
            let (kk, cc) = if i == 0 {
                (k[0], d[0])
            } else {
                (k[i - 1] + k[i], d[i - 1] + d[i])
            };
            a[i][i] = Complex::new(kk - w * w * m[i], w * cc);
            if i > 0 {
                a[i][i - 1] = Complex::new(-k[i - 1], -w * d[i - 1]);
            }
            if i < n - 1 {
                a[i][i + 1] = Complex::new(-k[i], -w * d[i]);
            }
        }
        let mut b = [
            Complex::new(1.0, 0.0),
            Complex::new(0.0, 0.0),
            Complex::new(0.0, 0.0),
            Complex::new(0.0, 0.0),
        ];
        for col in 0..n {
            let p = (col..n)
                .max_by(|&x, &y| a[x][col].norm().total_cmp(&a[y][col].norm()))
                .unwrap();
            a.swap(col, p);
            b.swap(col, p);
            for row in col + 1..n {
                let f = a[row][col] / a[col][col];
                for j in col..n {
                    let v = a[col][j];
                    a[row][j] -= f * v;
                }
                let v = b[col];
                b[row] -= f * v;
            }
        }
        let mut q = [Complex::new(0.0, 0.0); 4];
        for i in (0..n).rev() {
            let mut s = b[i];
            for j in i + 1..n {
                s -= a[i][j] * q[j];
            }
            q[i] = s / a[i][i];
        }
        Complex::new(1.0, 0.0) / (Complex::new(0.0, w) * q[0])
    }

    #[test]
    fn the_chains_agree_with_the_sources_own_formulation_in_every_band() {
        for (fg, fp, factor) in [
            (80.0, 50.0, 1.0),
            (70.0, 30.0, 0.6),
            (95.0, 65.0, 1.8),
            (30.0, 50.0, 1.0),
        ] {
            for chain in KIT_TRANSLATIONAL.iter().chain(&KIT_ROTATIONAL) {
                let net = chain.network(fg, fp).scaled(factor);
                for &f in impedance_bands_hz() {
                    let z = net.impedance(f);
                    let r = kit_reference(chain, fg, fp, factor, f);
                    assert!(
                        (z - r).norm() <= 1e-9 * r.norm(),
                        "{} at {fg}/{fp} N ×{factor}, {f} Hz: {z} vs {r}",
                        chain.name
                    );
                }
            }
        }
    }

    #[test]
    fn kit_values_the_survey_reproduced() {
        // the reference notes: TX at 30/50 N, 42 Hz: |Z| ≈ 92 N s/m (91.5 at +46.9°)
        let (z, ph) = modulus_phase(KIT_TX.network(30.0, 50.0).impedance(42.0));
        assert!((z - 91.5).abs() < 0.1 && (ph - 46.9).abs() < 0.1, "{z} {ph}");
        // the chain's parameters at 30/50 N as the notes tabulate them
        let n = KIT_TZ.network(30.0, 50.0);
        assert!((n.skin - 0.000462).abs() < 1e-6);
        assert!((n.mass[2] - 0.6703).abs() < 1e-4);
        assert!((n.link[2].k - 3.4867e6).abs() < 1e3);
    }

    /// Dong, Welcome, McDowell & Wu 2013 (J. Sound Vib. 332:1125), Table 2,
    /// xh, 30 N grip / 50 N push: a network of another topology (two
    /// branches to the handle), to test the general network code against
    /// the paper's published natural frequencies with the handle held:
    /// 26.7 / 90.9 / 188.5 Hz.
    fn dong_xh_t2() -> Network {
        let l = |a, b, k, c| Link { a, b, k, c };
        Network {
            skin: 0.015 + 0.016,
            mass: [0.344, 0.178, 0.081],
            masses: 3,
            link: [
                l(Node::Mass(0), Node::Ground, 1611.0, 12.8),
                l(Node::Mass(0), Node::Mass(1), 9988.0, 36.0),
                l(Node::Mass(1), Node::Mass(2), 3991.0, 56.2),
                l(Node::Handle, Node::Mass(1), 43205.0, 57.0),
                l(Node::Handle, Node::Mass(2), 109271.0, 65.8),
            ],
            links: 5,
        }
    }

    /// Undamped natural frequencies with the handle held (the internal
    /// masses on their springs), Hz, ascending.
    fn held_frequencies(n: &Network) -> Vec<f64> {
        let mut k = nalgebra::DMatrix::<f64>::zeros(n.masses, n.masses);
        for l in n.links() {
            match (l.a, l.b) {
                (Node::Mass(i), Node::Mass(j)) => {
                    k[(i, i)] += l.k;
                    k[(j, j)] += l.k;
                    k[(i, j)] -= l.k;
                    k[(j, i)] -= l.k;
                }
                (Node::Mass(i), _) | (_, Node::Mass(i)) => k[(i, i)] += l.k,
                _ => {}
            }
        }
        // M^-1/2 K M^-1/2
        let s: Vec<f64> = (0..n.masses).map(|i| 1.0 / n.mass[i].sqrt()).collect();
        for i in 0..n.masses {
            for j in 0..n.masses {
                k[(i, j)] *= s[i] * s[j];
            }
        }
        let mut f: Vec<f64> = k
            .symmetric_eigenvalues()
            .iter()
            .map(|w2| w2.sqrt() / (2.0 * PI))
            .collect();
        f.sort_by(f64::total_cmp);
        f
    }

    #[test]
    fn a_two_branch_network_gives_the_papers_natural_frequencies() {
        let f = held_frequencies(&dong_xh_t2());
        for (got, paper) in f.iter().zip([26.7, 90.9, 188.5]) {
            assert!((got - paper).abs() <= 0.002 * paper, "{f:?}");
        }
        // and its driving point is mass-like in xh, as measured hands are
        let (_, ph) = modulus_phase(dong_xh_t2().impedance(16.0));
        assert!(ph > 30.0, "{ph}");
    }

    #[test]
    fn two_independent_sources_agree_in_xh_within_a_quarter_above_40_hz() {
        // KIT TX and Dong 2013 T2 at 30 N grip / 50 N push, 40–500 Hz
        let kit = KIT_TX.network(30.0, 50.0);
        let dong = dong_xh_t2();
        for &f in impedance_bands_hz().iter().filter(|f| **f >= 40.0) {
            let (a, b) = (kit.impedance(f).norm(), dong.impedance(f).norm());
            assert!((a / b - 1.0).abs() <= 0.25, "{f} Hz: KIT {a:.1}, Dong {b:.1}");
        }
    }

    #[test]
    fn human_hands_are_mass_like_and_small_the_article_s_springs_are_neither() {
        // the KIT hands of the operator range at the blow rate (42 Hz): |Z|
        // of tens to hundreds of N s/m; the article's spring hand sample-1
        // on z (60 Hz relative to 3.5 kg, ζ = 0.7) is spring-like and far stiffer
        for (fg, fp, s) in [(70.0, 30.0, SUBJECT_FACTOR.0), (95.0, 65.0, SUBJECT_FACTOR.1)] {
            let h = HandArm::kit(fg, fp, s);
            for (k, n) in h.translational.iter().enumerate() {
                let (z, _) = modulus_phase(n.impedance(42.0));
                assert!(z > 20.0 && z < 1200.0, "axis {k} at {fg}/{fp} ×{s}: {z}");
            }
            let (_, ph) = modulus_phase(h.translational[0].impedance(16.0));
            assert!(ph > 0.0, "xh mass-like at 16 Hz: {ph}");
        }
        let spring = spring_hand_impedance(3.5, 60.0, 0.7, 42.0);
        let (z, ph) = modulus_phase(spring);
        assert!(z > 2500.0 && ph < 0.0, "{z} {ph}");
    }

    #[test]
    fn the_subject_factor_scales_the_impedance_and_keeps_the_frequencies() {
        let n = KIT_TZ.network(80.0, 50.0);
        for &f in impedance_bands_hz() {
            let (a, b) = (n.impedance(f), n.scaled(1.5).impedance(f));
            assert!((b - a * 1.5).norm() <= 1e-9 * b.norm());
        }
    }

    #[test]
    fn the_push_preloads_every_link_of_a_chain_and_needs_a_static_path() {
        let n = KIT_TZ.network(80.0, 50.0);
        let p = n.preload(50.0).unwrap();
        for f in &p[..4] {
            assert!((f - 50.0).abs() < 1e-9, "{p:?}");
        }
        assert!(n.static_stiffness() > 100.0);
        // the two-branch network shares it between its branches, in statics
        let d = dong_xh_t2();
        let p = d.preload(10.0).unwrap();
        assert!((p[0] - 10.0).abs() < 1e-9 && (p[3] + p[4] - 10.0).abs() < 1e-9, "{p:?}");
        // the yh fit has no static path: it cannot carry a push
        let y = KIT_TY.network(80.0, 50.0);
        assert!(y.preload(10.0).is_none() && y.preload(0.0).is_some());
    }

    #[test]
    fn torsion_follows_the_chain_it_reduces_over_its_measured_band() {
        // at the middle and the corners of the people's range
        for (fg, fp) in [(80.0, 50.0), (70.0, 30.0), (95.0, 65.0), (95.0, 30.0), (70.0, 65.0)] {
            let h = HandArm::kit(fg, fp, 1.0);
            for (t, c) in h.torsional.iter().zip(BASICENTRIC.map(kit_rotational).iter()) {
                let net = c.network(fg, fp);
                assert!(
                    t.k >= 0.0 && t.c > 0.0 && t.c < 1.0 && t.k < 100.0,
                    "{} at {fg}/{fp}: {t:?}",
                    c.name
                );
                for &f in impedance_bands_hz().iter().filter(|f| **f <= ROTATIONAL_MEASURED_HZ.1) {
                    let r = t.impedance(f).norm() / net.impedance(f).norm();
                    assert!(r > 0.4 && r < 2.0, "{} at {fg}/{fp} N, {f} Hz: ratio {r}", c.name);
                }
            }
            // about the pitch axis the band shows a spring the clamped chain lacks statically
            assert!(h.torsional[0].k > 20.0 && h.translational[0].static_stiffness() > 0.0);
        }
    }

    #[test]
    fn the_chains_reproduce_the_parameters_the_survey_tabulates() {
        // the reference notes (shared/reference/hand-arm-literature.md, from
        // the repository's files independently of this code) tabulate xh and
        // zh at grip 30 N / push 50 N: masses to 0.1 g, stiffnesses to 1 N/m,
        // dampings to 0.1 N s/m
        let close = |got: f64, want: f64, tol: f64, what: &str| {
            assert!((got - want).abs() <= tol, "{what}: {got} vs {want}");
        };
        for (chain, m, k, d) in [
            (
                KIT_TX,
                [0.0009, 0.0665, 0.1601, 0.2573],
                [391_830.0, 90_327.0, 5_794.0, 872.0],
                [294.4, 137.7, 44.3, 13.5],
            ),
            (
                KIT_TZ,
                [0.0005, 0.0768, 0.2596, 0.6703],
                [512_341.0, 39_290.0, 3_486_706.0, 380.0],
                [313.4, 145.1, 576.0, 96.4],
            ),
        ] {
            let got_m = KitChain::eval(&chain.m, 30.0, 50.0);
            let got_k = KitChain::eval(&chain.k, 30.0, 50.0);
            let got_d = KitChain::eval(&chain.d, 30.0, 50.0);
            for j in 0..4 {
                close(got_m[j], m[j], 0.5e-4, &format!("{} m{}", chain.name, j + 1));
                close(got_k[j], k[j], 0.5, &format!("{} k{}", chain.name, j + 1));
                close(got_d[j], d[j], 0.05, &format!("{} d{}", chain.name, j + 1));
            }
        }
    }

    #[test]
    fn people_span_a_band_of_impedance_and_the_article_s_hands_lie_above_it() {
        for axis in 0..3 {
            let (lo, hi) = human_impedance_range(axis, BLOW_RATE_HZ);
            assert!(lo > 10.0 && hi < 1500.0 && hi > 2.0 * lo, "axis {axis}: {lo}–{hi}");
            // the default person lies inside
            let z = HandArm::kit(DEFAULT_GRIP_FORCE_N, 50.0, 1.0).translational[axis]
                .impedance(BLOW_RATE_HZ)
                .norm();
            assert!(z > lo && z < hi);
        }
        // Table 3's sample-1 (17/30/60 Hz, ζ 0.7 on the 3.5 kg tool): far above on every axis
        for (axis, hz) in [17.0, 30.0, 60.0].into_iter().enumerate() {
            let z = spring_hand_impedance(3.5, hz, 0.7, BLOW_RATE_HZ).norm();
            assert!(z > human_impedance_range(axis, BLOW_RATE_HZ).1, "axis {axis}: {z}");
        }
    }

    #[test]
    fn the_hold_changes_the_chains_impedance_by_less_than_two_percent_from_10_hz() {
        // every corner of the people's forces, the subject factor's bounds,
        // both ends of the measured postures and a fast re-levelling
        for (fg, fp) in [(70.0, 30.0), (95.0, 65.0), (70.0, 65.0), (95.0, 30.0), (80.0, 50.0)] {
            for factor in [SUBJECT_FACTOR.0, 1.0, SUBJECT_FACTOR.1] {
                for (d, relevel) in [(0.30, 1.5), (0.90, 1.5), (0.60, 1.5), (0.30, 4.0)] {
                    let hold = Hold::of(d, 0.0743, factor, relevel, 0.5);
                    let a = HandArm::kit(fg, fp, factor).held(hold);
                    for axis in 0..3 {
                        for &f in impedance_bands_hz() {
                            let chain = a.translational[axis].impedance(f);
                            let change = (a.impedance(axis, f) - chain).norm() / chain.norm();
                            assert!(
                                change < HOLD_MAX_IMPEDANCE_CHANGE,
                                "{fg}/{fp} N ×{factor}, {d} m, τ {relevel} s, axis {axis}, {f} Hz: {:.2} %",
                                100.0 * change
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_hold_is_lin_s_operator_on_the_grip_s_lever_and_carries_steady_loads() {
        // Lin, Radwin & Richard 2003: 1 721 N/m at 30 cm, 1 195 N/m at 90 cm
        assert_eq!(lin_stiffness(0.30), 1721.0);
        assert_eq!(lin_stiffness(0.90), 1195.0);
        assert!((lin_stiffness(0.60) - 1458.0).abs() < 1e-9);
        let h = Hold::of(0.30, 0.1, 1.0, 2.0, 0.5);
        assert!((h.k_roll - 17.21).abs() < 1e-9, "{h:?}");
        // damping from their mean inertia (0.0099 M, 0.0072 F kg m²)
        assert!((h.c_roll - 2.0 * 0.5 * (17.21f64 * 0.00855).sqrt()).abs() < 1e-12);
        assert!((h.ki_roll - 17.21 / 2.0).abs() < 1e-12 && (h.ki_y - 1721.0 / 2.0).abs() < 1e-9);
        // the yh chain has no static path; with the hold, the grip's height is
        // held ever more stiffly as the frequency falls (the integral action)
        let a = HandArm::kit(80.0, 50.0, 1.0).held(Hold::of(0.6, 0.0743, 1.0, 1.5, 0.5));
        assert!(a.translational[1].static_stiffness() < MIN_STATIC_STIFFNESS);
        let k_at = |f: f64| a.impedance(1, f).norm() * 2.0 * PI * f;
        assert!(
            k_at(0.05) > 1.9 * k_at(0.1) && k_at(0.05) > 1.0e3,
            "{} {}",
            k_at(0.05),
            k_at(0.1)
        );
        // and the roll hold dominates the hand's own torsion about zh at 1 Hz
        assert!(a.hold.roll_impedance(1.0).norm() > a.torsional[2].impedance(1.0).norm());
    }

    #[test]
    fn the_basicentric_mapping_is_a_pistol_grip_in_line() {
        // tool x (transverse) → xh, y (along the handle) → yh, z (the
        // spindle, the push) → zh: the operator's networks on the tool's
        // axes are the chains of those directions, translational and torsional
        assert_eq!(BASICENTRIC.map(Basicentric::name), ["xh", "yh", "zh"]);
        let h = HandArm::kit(80.0, 50.0, 1.0);
        for (k, name) in ["TX", "TY", "TZ"].into_iter().enumerate() {
            let c = KIT_TRANSLATIONAL.iter().find(|c| c.name == name).unwrap();
            assert_eq!(h.translational[k], c.network(80.0, 50.0), "tool axis {k}");
        }
        for (k, name) in ["RX", "RY", "RZ"].into_iter().enumerate() {
            let c = KIT_ROTATIONAL.iter().find(|c| c.name == name).unwrap();
            assert_eq!(
                h.torsional[k],
                Torsion::of(&c.network(80.0, 50.0)),
                "about tool axis {k}"
            );
        }
        // only zh carries a push statically (the yh fit has no static path)
        assert!(h.translational[2].preload(50.0).is_some() && h.translational[1].preload(50.0).is_none());
    }
}
