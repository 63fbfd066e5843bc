//! # deform-materials
//!
//! The built-in constitutive laws of deform (`docs/conventions.md`), one model per
//! file, each implementing [`deform_core::Material`] generically over the scalar:
//!
//! * [`elastic`]: `linear`, `stvk`, `neo-hookean`, `neo-hookean-j`,
//!   `bounded-neo-hookean`, `fixed-corotated`, and the rubber laws `ogden`, `yeoh`,
//!   `arruda-boyce`, `gent`;
//! * [`plastic`]: von Mises on Hencky strain, Bargteil 2007, snow (Stomakhin 2013),
//!   composed with any elastic law by the parameter `plasticity`;
//! * [`curves`]: homogeneous stress–stretch curves (uniaxial, equibiaxial, planar,
//!   principal), the engine of `deform curves`;
//! * [`viscoelastic`]: `viscoelastic`, Maxwell branches on a Neo-Hookean base
//!   (Reese & Govindjee 1998), a law with a per-particle history;
//! * [`sensitivity`]: ∂(∂ψ/∂σ)/∂θ of the rubber laws, for `deform fit`'s Jacobian;
//! * [`registry`], which registers every model under the name users type, and
//!   [`samples`], one parameter set per model (and per plastic combination) that the
//!   conformance suite ([`deform_core::material::conformance`]) runs over.

// `!(x > 0)` is deliberate: NaN input must take the "invalid" branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod curves;
pub mod elastic;
pub mod plastic;
pub mod sensitivity;
pub mod viscoelastic;

use std::sync::Arc;

use deform_core::material::conformance::{ConformanceOptions, PlasticExpectation};
use deform_core::material::{FnFactory, MaterialRegistry, Params};

/// A registry holding every built-in model.
pub fn registry() -> MaterialRegistry {
    let mut r = MaterialRegistry::new();
    for (info, f64, f32) in elastic::builtins() {
        r.register(Arc::new(FnFactory::new(info, f64, f32)))
            .expect("built-in names are unique");
    }
    r.register(Arc::new(FnFactory::new(
        viscoelastic::info(),
        viscoelastic::create::<f64>,
        viscoelastic::create::<f32>,
    )))
    .expect("built-in names are unique");
    register_plugin_crates(&mut r);
    r
}

/// A sample parameter set of a registered model, with what the conformance suite may
/// expect of it.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Registered model name.
    pub model: &'static str,
    /// Short label for messages, e.g. `neo-hookean+von-mises`.
    pub label: String,
    /// The parameter table.
    pub params: Params,
    /// Lamé parameters (μ, λ) the table amounts to, Pa.
    pub lame: (f64, f64),
    /// Whether the law is objective (all but `linear`).
    pub objective: bool,
    /// Plastic expectations, if the sample is plastic.
    pub plastic: Option<PlasticExpectation>,
}

impl Sample {
    /// Conformance options for this sample (default sample count and tolerances).
    pub fn conformance_options(&self) -> ConformanceOptions {
        ConformanceOptions {
            objective: self.objective,
            lame: Some(self.lame),
            plastic: self.plastic,
            ..ConformanceOptions::default()
        }
    }
}

/// One sample per built-in elastic model (μ = 100 Pa, λ = 27.78 Pa, or the same
/// reference moduli for the rubber laws; one given as E, ν instead), and every elastic model with each plastic model.
pub fn samples() -> Vec<Sample> {
    let (mu, lambda) = (100.0, 27.78);
    let lame_params = |p: Params| p.with("mu", mu).with("lambda", lambda);
    // The rubber laws with the same reference moduli: μ₀ = 100 Pa, κ = λ + 2μ₀/3.
    let kappa = lambda + 2.0 * mu / 3.0;
    let ab = elastic::arruda_boyce::ArrudaBoyce {
        mu: 100.0,
        lambda_m: 3.0,
        kappa,
    };
    let ab_mu0 = ab.shear_modulus();
    let models: Vec<(&'static str, Params, (f64, f64))> = vec![
        ("linear", lame_params(Params::new()), (mu, lambda)),
        ("stvk", lame_params(Params::new()), (mu, lambda)),
        ("neo-hookean", lame_params(Params::new()), (mu, lambda)),
        ("neo-hookean-j", lame_params(Params::new()), (mu, lambda)),
        (
            "bounded-neo-hookean",
            lame_params(Params::new().with("stress_bound", 80.0)),
            (mu, lambda),
        ),
        ("fixed-corotated", lame_params(Params::new()), (mu, lambda)),
        (
            "ogden",
            Params::new()
                .with("mu1", 100.0)
                .with("alpha1", 1.5)
                .with("mu2", 5.0)
                .with("alpha2", 5.0)
                .with("mu3", -12.5)
                .with("alpha3", -2.0)
                .with("kappa", kappa),
            (mu, lambda),
        ),
        (
            "yeoh",
            Params::new()
                .with("c10", 50.0)
                .with("c20", -2.0)
                .with("c30", 0.3)
                .with("kappa", kappa),
            (mu, lambda),
        ),
        (
            "arruda-boyce",
            Params::new()
                .with("mu", ab.mu)
                .with("lambda_m", ab.lambda_m)
                .with("kappa", kappa),
            (ab_mu0, kappa - 2.0 * ab_mu0 / 3.0),
        ),
        (
            "gent",
            Params::new()
                .with("mu", mu)
                .with("jm", 20.0)
                .with("kappa", kappa),
            (mu, lambda),
        ),
    ];
    let plastic: [(&str, Params, PlasticExpectation); 4] = [
        (
            "von-mises",
            Params::new()
                .with("plasticity", "von-mises")
                .with("yield_stress", 5.0)
                .with("hardening", 10.0),
            PlasticExpectation {
                exact: true,
                isochoric: true,
            },
        ),
        (
            "bargteil",
            Params::new()
                .with("plasticity", "bargteil")
                .with("yield_stress", 5.0)
                .with("hardening", 10.0),
            PlasticExpectation {
                exact: false,
                isochoric: true,
            },
        ),
        (
            "bargteil(rate 0.5)",
            Params::new()
                .with("plasticity", "bargteil")
                .with("yield_stress", 5.0)
                .with("plastic_flow_rate", 0.5),
            PlasticExpectation {
                exact: false,
                isochoric: true,
            },
        ),
        (
            "snow",
            Params::new().with("plasticity", "snow"),
            PlasticExpectation {
                exact: true,
                isochoric: false,
            },
        ),
    ];
    let mut out = Vec::new();
    for (model, own, lame) in &models {
        out.push(Sample {
            model,
            label: model.to_string(),
            params: own.clone(),
            lame: *lame,
            objective: *model != "linear",
            plastic: None,
        });
        for (pname, pp, expect) in &plastic {
            let mut params = own.clone();
            for (k, v) in pp.iter() {
                params.insert(k, v.clone());
            }
            out.push(Sample {
                model,
                label: format!("{model}+{pname}"),
                params,
                lame: *lame,
                objective: *model != "linear",
                plastic: Some(*expect),
            });
        }
    }
    // The viscoelastic law: its point-wise methods are the instantaneous response,
    // whose small-strain limit is (μ₀, λ₀); with and without plasticity on the
    // equilibrium branch (done in its history update, so no plastic expectation here).
    let ve = lame_params(Params::new())
        .with("g1", 0.4)
        .with("tau1", 0.1)
        .with("g2", 0.2)
        .with("tau2", 2.0);
    out.push(Sample {
        model: viscoelastic::NAME,
        label: viscoelastic::NAME.into(),
        params: ve.clone(),
        lame: (mu, lambda),
        objective: true,
        plastic: None,
    });
    out.push(Sample {
        model: viscoelastic::NAME,
        label: format!("{}(von-mises equilibrium)", viscoelastic::NAME),
        params: ve
            .with("plasticity", "von-mises")
            .with("yield_stress", 5.0)
            .with("hardening", 10.0),
        lame: (mu, lambda),
        objective: true,
        plastic: None,
    });
    // The same Neo-Hookean from (E, ν): E = 2μ(1 + ν), ν = λ / (2(λ + μ)).
    let nu = lambda / (2.0 * (lambda + mu));
    out.push(Sample {
        model: "neo-hookean",
        label: "neo-hookean(E, nu)".into(),
        params: Params::new()
            .with("youngs_modulus", 2.0 * mu * (1.0 + nu))
            .with("poisson_ratio", nu)
            .with("density", 1200.0),
        lame: (mu, lambda),
        objective: true,
        plastic: None,
    });
    out
}

/// Registers the plugin crates of `plugins/` linked statically (their rlibs). This is
/// the one place the CLI (`deform curves --material`, `deform materials`) and the scene
/// loader (`model = "mooney-rivlin"`) get them from; the same crates also build as
/// cdylibs to load at run time (`docs/plugins.md`).
pub fn register_plugin_crates(r: &mut MaterialRegistry) {
    for factory in [
        mooney_rivlin::factory(),
        generalized_mooney_rivlin::factory(),
        knowles::factory(),
    ] {
        r.register(factory).expect("plugin crate names are unique");
    }
}
