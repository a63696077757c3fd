//! DOP853: the explicit Runge–Kutta pair of order 8(5,3) by Dormand and Prince, with 7th-order dense output.
//!
//! The coefficients and the step follow Hairer's `dop853.f` (Hairer, Nørsett
//! & Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., and
//! the same tableau as SciPy's `DOP853`): twelve stages per step, the first
//! one reused from the previous step's end (FSAL through stage 13), an error
//! estimate that blends the 5th- and 3rd-order embedded solutions, and three
//! extra stages for the dense output.

// The digits are kept exactly as printed in dop853.f, so that they can be
// checked against it line by line; f64 simply rounds the surplus away.
#![allow(clippy::excessive_precision)]

use nalgebra::SVector;

use super::solution::{Interpolant, Solution};
use super::{Integrator, Options, Rhs, Scheme, System, Tol, drive};

pub(crate) const C2: f64 = 0.526001519587677318785587544488e-01;
pub(crate) const C3: f64 = 0.789002279381515978178381316732e-01;
pub(crate) const C4: f64 = 0.118350341907227396726757197510e+00;
pub(crate) const C5: f64 = 0.281649658092772603273242802490e+00;
pub(crate) const C6: f64 = 0.333333333333333333333333333333e+00;
pub(crate) const C7: f64 = 0.25e+00;
pub(crate) const C8: f64 = 0.307692307692307692307692307692e+00;
pub(crate) const C9: f64 = 0.651282051282051282051282051282e+00;
pub(crate) const C10: f64 = 0.6e+00;
pub(crate) const C11: f64 = 0.857142857142857142857142857142e+00;
pub(crate) const C14: f64 = 0.1e+00;
pub(crate) const C15: f64 = 0.2e+00;
pub(crate) const C16: f64 = 0.777777777777777777777777777778e+00;

pub(crate) const B1: f64 = 5.42937341165687622380535766363e-2;
pub(crate) const B6: f64 = 4.45031289275240888144113950566e0;
pub(crate) const B7: f64 = 1.89151789931450038304281599044e0;
pub(crate) const B8: f64 = -5.8012039600105847814672114227e0;
pub(crate) const B9: f64 = 3.1116436695781989440891606237e-1;
pub(crate) const B10: f64 = -1.52160949662516078556178806805e-1;
pub(crate) const B11: f64 = 2.01365400804030348374776537501e-1;
pub(crate) const B12: f64 = 4.47106157277725905176885569043e-2;

pub(crate) const BHH1: f64 = 0.244094488188976377952755905512e+00;
pub(crate) const BHH2: f64 = 0.733846688281611857341361741547e+00;
pub(crate) const BHH3: f64 = 0.220588235294117647058823529412e-01;

pub(crate) const ER1: f64 = 0.1312004499419488073250102996e-01;
pub(crate) const ER6: f64 = -0.1225156446376204440720569753e+01;
pub(crate) const ER7: f64 = -0.4957589496572501915214079952e+00;
pub(crate) const ER8: f64 = 0.1664377182454986536961530415e+01;
pub(crate) const ER9: f64 = -0.3503288487499736816886487290e+00;
pub(crate) const ER10: f64 = 0.3341791187130174790297318841e+00;
pub(crate) const ER11: f64 = 0.8192320648511571246570742613e-01;
pub(crate) const ER12: f64 = -0.2235530786388629525884427845e-01;

pub(crate) const A21: f64 = 5.26001519587677318785587544488e-2;
pub(crate) const A31: f64 = 1.97250569845378994544595329183e-2;
pub(crate) const A32: f64 = 5.91751709536136983633785987549e-2;
pub(crate) const A41: f64 = 2.95875854768068491816892993775e-2;
pub(crate) const A43: f64 = 8.87627564304205475450678981324e-2;
pub(crate) const A51: f64 = 2.41365134159266685502369798665e-1;
pub(crate) const A53: f64 = -8.84549479328286085344864962717e-1;
pub(crate) const A54: f64 = 9.24834003261792003115737966543e-1;
pub(crate) const A61: f64 = 3.7037037037037037037037037037e-2;
pub(crate) const A64: f64 = 1.70828608729473871279604482173e-1;
pub(crate) const A65: f64 = 1.25467687566822425016691814123e-1;
pub(crate) const A71: f64 = 3.7109375e-2;
pub(crate) const A74: f64 = 1.70252211019544039314978060272e-1;
pub(crate) const A75: f64 = 6.02165389804559606850219397283e-2;
pub(crate) const A76: f64 = -1.7578125e-2;

pub(crate) const A81: f64 = 3.70920001185047927108779319836e-2;
pub(crate) const A84: f64 = 1.70383925712239993810214054705e-1;
pub(crate) const A85: f64 = 1.07262030446373284651809199168e-1;
pub(crate) const A86: f64 = -1.53194377486244017527936158236e-2;
pub(crate) const A87: f64 = 8.27378916381402288758473766002e-3;
pub(crate) const A91: f64 = 6.24110958716075717114429577812e-1;
pub(crate) const A94: f64 = -3.36089262944694129406857109825e0;
pub(crate) const A95: f64 = -8.68219346841726006818189891453e-1;
pub(crate) const A96: f64 = 2.75920996994467083049415600797e1;
pub(crate) const A97: f64 = 2.01540675504778934086186788979e1;
pub(crate) const A98: f64 = -4.34898841810699588477366255144e1;
pub(crate) const A101: f64 = 4.77662536438264365890433908527e-1;
pub(crate) const A104: f64 = -2.48811461997166764192642586468e0;
pub(crate) const A105: f64 = -5.90290826836842996371446475743e-1;
pub(crate) const A106: f64 = 2.12300514481811942347288949897e1;
pub(crate) const A107: f64 = 1.52792336328824235832596922938e1;
pub(crate) const A108: f64 = -3.32882109689848629194453265587e1;
pub(crate) const A109: f64 = -2.03312017085086261358222928593e-2;

pub(crate) const A111: f64 = -9.3714243008598732571704021658e-1;
pub(crate) const A114: f64 = 5.18637242884406370830023853209e0;
pub(crate) const A115: f64 = 1.09143734899672957818500254654e0;
pub(crate) const A116: f64 = -8.14978701074692612513997267357e0;
pub(crate) const A117: f64 = -1.85200656599969598641566180701e1;
pub(crate) const A118: f64 = 2.27394870993505042818970056734e1;
pub(crate) const A119: f64 = 2.49360555267965238987089396762e0;
pub(crate) const A1110: f64 = -3.0467644718982195003823669022e0;
pub(crate) const A121: f64 = 2.27331014751653820792359768449e0;
pub(crate) const A124: f64 = -1.05344954667372501984066689879e1;
pub(crate) const A125: f64 = -2.00087205822486249909675718444e0;
pub(crate) const A126: f64 = -1.79589318631187989172765950534e1;
pub(crate) const A127: f64 = 2.79488845294199600508499808837e1;
pub(crate) const A128: f64 = -2.85899827713502369474065508674e0;
pub(crate) const A129: f64 = -8.87285693353062954433549289258e0;
pub(crate) const A1210: f64 = 1.23605671757943030647266201528e1;
pub(crate) const A1211: f64 = 6.43392746015763530355970484046e-1;

pub(crate) const A141: f64 = 5.61675022830479523392909219681e-2;
pub(crate) const A147: f64 = 2.53500210216624811088794765333e-1;
pub(crate) const A148: f64 = -2.46239037470802489917441475441e-1;
pub(crate) const A149: f64 = -1.24191423263816360469010140626e-1;
pub(crate) const A1410: f64 = 1.5329179827876569731206322685e-1;
pub(crate) const A1411: f64 = 8.20105229563468988491666602057e-3;
pub(crate) const A1412: f64 = 7.56789766054569976138603589584e-3;
pub(crate) const A1413: f64 = -8.298e-3;

pub(crate) const A151: f64 = 3.18346481635021405060768473261e-2;
pub(crate) const A156: f64 = 2.83009096723667755288322961402e-2;
pub(crate) const A157: f64 = 5.35419883074385676223797384372e-2;
pub(crate) const A158: f64 = -5.49237485713909884646569340306e-2;
pub(crate) const A1511: f64 = -1.08347328697249322858509316994e-4;
pub(crate) const A1512: f64 = 3.82571090835658412954920192323e-4;
pub(crate) const A1513: f64 = -3.40465008687404560802977114492e-4;
pub(crate) const A1514: f64 = 1.41312443674632500278074618366e-1;
pub(crate) const A161: f64 = -4.28896301583791923408573538692e-1;
pub(crate) const A166: f64 = -4.69762141536116384314449447206e0;
pub(crate) const A167: f64 = 7.68342119606259904184240953878e0;
pub(crate) const A168: f64 = 4.06898981839711007970213554331e0;
pub(crate) const A169: f64 = 3.56727187455281109270669543021e-1;
pub(crate) const A1613: f64 = -1.39902416515901462129418009734e-3;
pub(crate) const A1614: f64 = 2.9475147891527723389556272149e0;
pub(crate) const A1615: f64 = -9.15095847217987001081870187138e0;

pub(crate) const D41: f64 = -0.84289382761090128651353491142e+01;
pub(crate) const D46: f64 = 0.56671495351937776962531783590e+00;
pub(crate) const D47: f64 = -0.30689499459498916912797304727e+01;
pub(crate) const D48: f64 = 0.23846676565120698287728149680e+01;
pub(crate) const D49: f64 = 0.21170345824450282767155149946e+01;
pub(crate) const D410: f64 = -0.87139158377797299206789907490e+00;
pub(crate) const D411: f64 = 0.22404374302607882758541771650e+01;
pub(crate) const D412: f64 = 0.63157877876946881815570249290e+00;
pub(crate) const D413: f64 = -0.88990336451333310820698117400e-01;
pub(crate) const D414: f64 = 0.18148505520854727256656404962e+02;
pub(crate) const D415: f64 = -0.91946323924783554000451984436e+01;
pub(crate) const D416: f64 = -0.44360363875948939664310572000e+01;

pub(crate) const D51: f64 = 0.10427508642579134603413151009e+02;
pub(crate) const D56: f64 = 0.24228349177525818288430175319e+03;
pub(crate) const D57: f64 = 0.16520045171727028198505394887e+03;
pub(crate) const D58: f64 = -0.37454675472269020279518312152e+03;
pub(crate) const D59: f64 = -0.22113666853125306036270938578e+02;
pub(crate) const D510: f64 = 0.77334326684722638389603898808e+01;
pub(crate) const D511: f64 = -0.30674084731089398182061213626e+02;
pub(crate) const D512: f64 = -0.93321305264302278729567221706e+01;
pub(crate) const D513: f64 = 0.15697238121770843886131091075e+02;
pub(crate) const D514: f64 = -0.31139403219565177677282850411e+02;
pub(crate) const D515: f64 = -0.93529243588444783865713862664e+01;
pub(crate) const D516: f64 = 0.35816841486394083752465898540e+02;

pub(crate) const D61: f64 = 0.19985053242002433820987653617e+02;
pub(crate) const D66: f64 = -0.38703730874935176555105901742e+03;
pub(crate) const D67: f64 = -0.18917813819516756882830838328e+03;
pub(crate) const D68: f64 = 0.52780815920542364900561016686e+03;
pub(crate) const D69: f64 = -0.11573902539959630126141871134e+02;
pub(crate) const D610: f64 = 0.68812326946963000169666922661e+01;
pub(crate) const D611: f64 = -0.10006050966910838403183860980e+01;
pub(crate) const D612: f64 = 0.77771377980534432092869265740e+00;
pub(crate) const D613: f64 = -0.27782057523535084065932004339e+01;
pub(crate) const D614: f64 = -0.60196695231264120758267380846e+02;
pub(crate) const D615: f64 = 0.84320405506677161018159903784e+02;
pub(crate) const D616: f64 = 0.11992291136182789328035130030e+02;

pub(crate) const D71: f64 = -0.25693933462703749003312586129e+02;
pub(crate) const D76: f64 = -0.15418974869023643374053993627e+03;
pub(crate) const D77: f64 = -0.23152937917604549567536039109e+03;
pub(crate) const D78: f64 = 0.35763911791061412378285349910e+03;
pub(crate) const D79: f64 = 0.93405324183624310003907691704e+02;
pub(crate) const D710: f64 = -0.37458323136451633156875139351e+02;
pub(crate) const D711: f64 = 0.10409964950896230045147246184e+03;
pub(crate) const D712: f64 = 0.29840293426660503123344363579e+02;
pub(crate) const D713: f64 = -0.43533456590011143754432175058e+02;
pub(crate) const D714: f64 = 0.96324553959188282948394950600e+02;
pub(crate) const D715: f64 = -0.39177261675615439165231486172e+02;
pub(crate) const D716: f64 = -0.14972683625798562581422125276e+03;

/// The DOP853 integrator: order 8, error estimated with embedded orders 5 and 3, 7th-order dense output.
///
/// Each accepted step costs 12 right-hand-side calls, plus 3 with dense
/// output; a rejected step costs 11.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Dop853 {
    /// The settings used for every run.
    pub options: Options,
}

impl Dop853 {
    /// An integrator with the given settings.
    pub fn new(options: Options) -> Self {
        Self { options }
    }

    /// Integrates `sys` from `(nu0, x0)` to `nu1`; `nu1 < nu0` integrates backward.
    ///
    /// # Errors
    ///
    /// See [`Integrator::integrate`].
    pub fn integrate<const N: usize, S: System<N>>(
        &self,
        sys: &mut S,
        nu0: f64,
        nu1: f64,
        x0: SVector<f64, N>,
    ) -> Result<Solution<N>, super::IntegrationFailure<N>> {
        drive::<Stages<N>, S, N>(&self.options, sys, nu0, nu1, x0)
    }
}

impl Integrator for Dop853 {
    fn integrate<const N: usize, S: System<N>>(
        &self,
        sys: &mut S,
        nu0: f64,
        nu1: f64,
        x0: SVector<f64, N>,
    ) -> Result<Solution<N>, super::IntegrationFailure<N>> {
        Dop853::integrate(self, sys, nu0, nu1, x0)
    }
}

/// The stages of the last attempted step; `k[i]` is Hairer's stage `i + 1`, `k[12]` the FSAL stage 13.
#[derive(Debug, Clone)]
pub(crate) struct Stages<const N: usize> {
    nu: f64,
    h: f64,
    y: SVector<f64, N>,
    y_new: SVector<f64, N>,
    k: [SVector<f64, N>; 13],
}

impl<const N: usize> Scheme<N> for Stages<N> {
    const HINIT_ORDER: f64 = 8.0;
    const EXPO_BASE: f64 = 1.0 / 8.0;
    const BETA_WEIGHT: f64 = 0.2;
    const SAFETY: f64 = 0.9;
    const FAC_MIN: f64 = 0.333;
    const FAC_MAX: f64 = 6.0;
    const BETA: f64 = 0.0;

    fn new() -> Self {
        let z = SVector::zeros();
        Self {
            nu: 0.0,
            h: 0.0,
            y: z,
            y_new: z,
            k: [z; 13],
        }
    }

    #[inline]
    fn attempt<S: System<N>>(
        &mut self,
        f: &mut Rhs<'_, S, N>,
        nu: f64,
        y: &SVector<f64, N>,
        f0: &SVector<f64, N>,
        h: f64,
        tol: Tol,
    ) -> (SVector<f64, N>, f64) {
        let y = *y;
        // The stages are written in place, so that no copy of thirteen state vectors
        // into `self` follows every attempt.
        let k = &mut self.k;
        k[0] = *f0;
        k[1] = f.eval(nu + C2 * h, &(y + k[0] * (h * A21)));
        k[2] = f.eval(nu + C3 * h, &(y + (k[0] * A31 + k[1] * A32) * h));
        k[3] = f.eval(nu + C4 * h, &(y + (k[0] * A41 + k[2] * A43) * h));
        k[4] = f.eval(
            nu + C5 * h,
            &(y + (k[0] * A51 + k[2] * A53 + k[3] * A54) * h),
        );
        k[5] = f.eval(
            nu + C6 * h,
            &(y + (k[0] * A61 + k[3] * A64 + k[4] * A65) * h),
        );
        k[6] = f.eval(
            nu + C7 * h,
            &(y + (k[0] * A71 + k[3] * A74 + k[4] * A75 + k[5] * A76) * h),
        );
        k[7] = f.eval(
            nu + C8 * h,
            &(y + (k[0] * A81 + k[3] * A84 + k[4] * A85 + k[5] * A86 + k[6] * A87) * h),
        );
        k[8] = f.eval(
            nu + C9 * h,
            &(y + (k[0] * A91 + k[3] * A94 + k[4] * A95 + k[5] * A96 + k[6] * A97 + k[7] * A98)
                * h),
        );
        k[9] = f.eval(
            nu + C10 * h,
            &(y + (k[0] * A101
                + k[3] * A104
                + k[4] * A105
                + k[5] * A106
                + k[6] * A107
                + k[7] * A108
                + k[8] * A109)
                * h),
        );
        k[10] = f.eval(
            nu + C11 * h,
            &(y + (k[0] * A111
                + k[3] * A114
                + k[4] * A115
                + k[5] * A116
                + k[6] * A117
                + k[7] * A118
                + k[8] * A119
                + k[9] * A1110)
                * h),
        );
        k[11] = f.eval(
            nu + h,
            &(y + (k[0] * A121
                + k[3] * A124
                + k[4] * A125
                + k[5] * A126
                + k[6] * A127
                + k[7] * A128
                + k[8] * A129
                + k[9] * A1210
                + k[10] * A1211)
                * h),
        );
        let incr = k[0] * B1
            + k[5] * B6
            + k[6] * B7
            + k[7] * B8
            + k[8] * B9
            + k[9] * B10
            + k[10] * B11
            + k[11] * B12;
        let y_new = y + incr * h;

        // Hairer's estimate: the 5th-order difference `err5` scaled by
        // err5 / sqrt(err5² + 0.01·err3²), which behaves like an 8th-order
        // error for the controller while staying robust when err5 is tiny.
        let sk = y.zip_map(&y_new, |a, b| tol.atol + tol.rtol * a.abs().max(b.abs()));
        let err3 = (incr - k[0] * BHH1 - k[8] * BHH2 - k[11] * BHH3)
            .component_div(&sk)
            .norm_squared();
        let err5 = (k[0] * ER1
            + k[5] * ER6
            + k[6] * ER7
            + k[7] * ER8
            + k[8] * ER9
            + k[9] * ER10
            + k[10] * ER11
            + k[11] * ER12)
            .component_div(&sk)
            .norm_squared();
        let mut deno = err5 + 0.01 * err3;
        if deno <= 0.0 {
            deno = 1.0;
        }
        let err = h.abs() * err5 * (1.0 / (N as f64 * deno)).sqrt();

        // Stage 13 stands for f at the end until `end_derivative` computes it.
        k[12] = k[11];
        self.nu = nu;
        self.h = h;
        self.y = y;
        self.y_new = y_new;
        (y_new, err)
    }

    fn end_derivative<S: System<N>>(&mut self, f: &mut Rhs<'_, S, N>) -> SVector<f64, N> {
        self.k[12] = f.eval(self.nu + self.h, &self.y_new);
        self.k[12]
    }

    fn interpolant<S: System<N>>(&mut self, f: &mut Rhs<'_, S, N>) -> Interpolant<N> {
        let (nu, h, y) = (self.nu, self.h, self.y);
        let [k1, _, _, _, _, k6, k7, k8, k9, k10, k11, k12, k13] = self.k;
        let ydiff = self.y_new - y;
        let bspl = k1 * h - ydiff;
        let c3 = ydiff - k13 * h - bspl;

        let k14 = f.eval(
            nu + C14 * h,
            &(y + (k1 * A141
                + k7 * A147
                + k8 * A148
                + k9 * A149
                + k10 * A1410
                + k11 * A1411
                + k12 * A1412
                + k13 * A1413)
                * h),
        );
        let k15 = f.eval(
            nu + C15 * h,
            &(y + (k1 * A151
                + k6 * A156
                + k7 * A157
                + k8 * A158
                + k11 * A1511
                + k12 * A1512
                + k13 * A1513
                + k14 * A1514)
                * h),
        );
        let k16 = f.eval(
            nu + C16 * h,
            &(y + (k1 * A161
                + k6 * A166
                + k7 * A167
                + k8 * A168
                + k9 * A169
                + k13 * A1613
                + k14 * A1614
                + k15 * A1615)
                * h),
        );

        let c4 = (k1 * D41
            + k6 * D46
            + k7 * D47
            + k8 * D48
            + k9 * D49
            + k10 * D410
            + k11 * D411
            + k12 * D412
            + k13 * D413
            + k14 * D414
            + k15 * D415
            + k16 * D416)
            * h;
        let c5 = (k1 * D51
            + k6 * D56
            + k7 * D57
            + k8 * D58
            + k9 * D59
            + k10 * D510
            + k11 * D511
            + k12 * D512
            + k13 * D513
            + k14 * D514
            + k15 * D515
            + k16 * D516)
            * h;
        let c6 = (k1 * D61
            + k6 * D66
            + k7 * D67
            + k8 * D68
            + k9 * D69
            + k10 * D610
            + k11 * D611
            + k12 * D612
            + k13 * D613
            + k14 * D614
            + k15 * D615
            + k16 * D616)
            * h;
        let c7 = (k1 * D71
            + k6 * D76
            + k7 * D77
            + k8 * D78
            + k9 * D79
            + k10 * D710
            + k11 * D711
            + k12 * D712
            + k13 * D713
            + k14 * D714
            + k15 * D715
            + k16 * D716)
            * h;
        Interpolant::Dop853([y, ydiff, bspl, c3, c4, c5, c6, c7])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector1;

    /// The rows of the Butcher matrix as (c_i, [(j, a_ij)]), stage numbers as in dop853.f.
    fn rows() -> Vec<(f64, Vec<(usize, f64)>)> {
        vec![
            (C2, vec![(1, A21)]),
            (C3, vec![(1, A31), (2, A32)]),
            (C4, vec![(1, A41), (3, A43)]),
            (C5, vec![(1, A51), (3, A53), (4, A54)]),
            (C6, vec![(1, A61), (4, A64), (5, A65)]),
            (C7, vec![(1, A71), (4, A74), (5, A75), (6, A76)]),
            (C8, vec![(1, A81), (4, A84), (5, A85), (6, A86), (7, A87)]),
            (
                C9,
                vec![(1, A91), (4, A94), (5, A95), (6, A96), (7, A97), (8, A98)],
            ),
            (
                C10,
                vec![
                    (1, A101),
                    (4, A104),
                    (5, A105),
                    (6, A106),
                    (7, A107),
                    (8, A108),
                    (9, A109),
                ],
            ),
            (
                C11,
                vec![
                    (1, A111),
                    (4, A114),
                    (5, A115),
                    (6, A116),
                    (7, A117),
                    (8, A118),
                    (9, A119),
                    (10, A1110),
                ],
            ),
            (
                1.0,
                vec![
                    (1, A121),
                    (4, A124),
                    (5, A125),
                    (6, A126),
                    (7, A127),
                    (8, A128),
                    (9, A129),
                    (10, A1210),
                    (11, A1211),
                ],
            ),
            (
                C14,
                vec![
                    (1, A141),
                    (7, A147),
                    (8, A148),
                    (9, A149),
                    (10, A1410),
                    (11, A1411),
                    (12, A1412),
                    (13, A1413),
                ],
            ),
            (
                C15,
                vec![
                    (1, A151),
                    (6, A156),
                    (7, A157),
                    (8, A158),
                    (11, A1511),
                    (12, A1512),
                    (13, A1513),
                    (14, A1514),
                ],
            ),
            (
                C16,
                vec![
                    (1, A161),
                    (6, A166),
                    (7, A167),
                    (8, A168),
                    (9, A169),
                    (13, A1613),
                    (14, A1614),
                    (15, A1615),
                ],
            ),
        ]
    }

    /// c of every stage, indexed by stage number (stage 13 is the FSAL stage at c = 1).
    fn c_of(stage: usize) -> f64 {
        [
            0.0, 0.0, C2, C3, C4, C5, C6, C7, C8, C9, C10, C11, 1.0, 1.0, C14, C15, C16,
        ][stage]
    }

    #[test]
    fn rows_sum_to_c() {
        // Row sums equal to c are the consistency condition of every stage;
        // a mistyped coefficient almost always breaks one of them.
        for (c, row) in rows() {
            let sum: f64 = row.iter().map(|&(_, a)| a).sum();
            assert!((sum - c).abs() < 1e-14, "row with c = {c}: sum {sum}");
        }
    }

    #[test]
    fn stage_order_conditions() {
        // Σ_j a_ij c_j = c_i² / 2 holds for all stages from the third on in
        // this tableau (a simplifying assumption of its construction), so it
        // checks every coefficient of those rows a second, independent way.
        for (c, row) in rows().into_iter().skip(1) {
            let sum: f64 = row.iter().map(|&(j, a)| a * c_of(j)).sum();
            assert!((sum - c * c / 2.0).abs() < 1e-13, "row with c = {c}: {sum}");
        }
    }

    #[test]
    fn weights_satisfy_quadrature_conditions_to_order_8() {
        // Σ b_i c_i^(q-1) = 1/q for q = 1..8 is necessary for order 8.
        let b = [
            (1, B1),
            (6, B6),
            (7, B7),
            (8, B8),
            (9, B9),
            (10, B10),
            (11, B11),
            (12, B12),
        ];
        for q in 1..=8 {
            let sum: f64 = b.iter().map(|&(i, bi)| bi * c_of(i).powi(q - 1)).sum();
            assert!((sum - 1.0 / f64::from(q)).abs() < 1e-14, "q = {q}: {sum}");
        }
        // The error weights are differences of two consistent weight sets.
        let er = [ER1, ER6, ER7, ER8, ER9, ER10, ER11, ER12];
        assert!(er.iter().sum::<f64>().abs() < 1e-14);
        assert!((BHH1 + BHH2 + BHH3 - 1.0).abs() < 1e-14);
    }

    #[test]
    fn dense_weights_vanish_in_sum() {
        // For a constant right-hand side the extension must reduce to the
        // straight line, so every row of D must sum to zero.
        let d = [
            [
                D41, D46, D47, D48, D49, D410, D411, D412, D413, D414, D415, D416,
            ],
            [
                D51, D56, D57, D58, D59, D510, D511, D512, D513, D514, D515, D516,
            ],
            [
                D61, D66, D67, D68, D69, D610, D611, D612, D613, D614, D615, D616,
            ],
            [
                D71, D76, D77, D78, D79, D710, D711, D712, D713, D714, D715, D716,
            ],
        ];
        for (i, row) in d.iter().enumerate() {
            let sum: f64 = row.iter().sum();
            assert!(sum.abs() < 1e-11, "row d{}: {sum}", i + 4);
        }
    }

    /// The error after `n` fixed steps of size `(b - a) / n` for x' = x·cos ν, x(0) = 1, whose solution is exp(sin ν).
    fn fixed_step_error(n: usize) -> f64 {
        let mut sys = |nu: f64, x: &Vector1<f64>| x * nu.cos();
        let mut f = Rhs {
            sys: &mut sys,
            evals: 0,
        };
        let mut st = <Stages<1> as Scheme<1>>::new();
        let tol = Tol {
            rtol: 1.0,
            atol: 1.0,
        };
        let (a, b) = (0.0, 6.0);
        let h = (b - a) / n as f64;
        let mut y = Vector1::new(1.0);
        for i in 0..n {
            let nu = a + h * i as f64;
            let f0 = f.eval(nu, &y);
            y = st.attempt(&mut f, nu, &y, &f0, h, tol).0;
        }
        (y[0] - b.sin().exp()).abs()
    }

    #[test]
    fn global_error_scales_with_order_8() {
        // Halving a fixed step must divide the global error by about 2^8.
        let e1 = fixed_step_error(12);
        let e2 = fixed_step_error(24);
        let order = (e1 / e2).log2();
        assert!(e2 > 1e-12, "errors too small to measure the order: {e2}");
        assert!((7.5..8.7).contains(&order), "observed order {order}");
    }

    #[test]
    fn dense_output_error_scales_with_order_7() {
        // One step from 0 with the dense output evaluated at s = 0.4: its
        // local error is O(h^8), so halving h divides it by about 2^8.
        let err = |h: f64| {
            let mut sys = |nu: f64, x: &Vector1<f64>| x * nu.cos();
            let mut f = Rhs {
                sys: &mut sys,
                evals: 0,
            };
            let mut st = <Stages<1> as Scheme<1>>::new();
            let y = Vector1::new(1.0);
            let f0 = f.eval(0.0, &y);
            let tol = Tol {
                rtol: 1.0,
                atol: 1.0,
            };
            st.attempt(&mut f, 0.0, &y, &f0, h, tol);
            st.end_derivative(&mut f);
            let interp = st.interpolant(&mut f);
            let nu = 0.4 * h;
            (interp.eval(0.4)[0] - nu.sin().exp()).abs()
        };
        let (e1, e2) = (err(0.8), err(0.4));
        let order = (e1 / e2).log2();
        assert!(e2 > 1e-12, "errors too small to measure the order: {e2}");
        assert!((7.3..8.8).contains(&order), "observed local order {order}");
    }
}
