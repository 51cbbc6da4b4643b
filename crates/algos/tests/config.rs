//! The configuration structs: TOML round trips, defaults, rejected fields and values.

use algos::nn::Activation;
use algos::policy::CovarianceKind;
use algos::{
    AlgoConfig, AlgoError, BbrlPpoConfig, BbrlTrplConfig, EpisodicConfig, PpoConfig, ProjectionKind,
};

#[test]
fn every_variant_round_trips_through_toml() {
    let cfgs = [
        AlgoConfig::Ppo(PpoConfig::default()),
        AlgoConfig::BbrlPpo(BbrlPpoConfig {
            episodic: EpisodicConfig {
                covariance: CovarianceKind::Full,
                ..Default::default()
            },
            ..Default::default()
        }),
        AlgoConfig::BbrlTrpl(BbrlTrplConfig {
            projection: ProjectionKind::W2Prec,
            ..Default::default()
        }),
    ];
    for cfg in cfgs {
        let text = toml::to_string(&cfg).unwrap();
        let back: AlgoConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, cfg, "{text}");
        cfg.validate().unwrap();
    }
}

#[test]
fn a_table_column_needs_only_the_rows_that_differ_from_the_defaults() {
    // Table 1 (reacher), BBRL-TRPL column.
    let text = r#"
        [bbrl_trpl]
        epsilon_mean = 0.05
        trust_region_loss_weight = 10.0
        projection = "kl"

        [bbrl_trpl.episodic]
        number_samples = 64
        learning_rate = 3e-4
        use_critic = false
        hidden_layers_policy = [32, 32]
        hidden_activation = "relu"
        covariance = "diagonal"
    "#;
    let AlgoConfig::BbrlTrpl(c) = toml::from_str::<AlgoConfig>(text).unwrap() else {
        panic!("wrong variant")
    };
    assert_eq!(c.episodic.number_samples, 64);
    assert_eq!(c.epsilon_mean, 0.05);
    assert_eq!(c.epsilon_cov, 0.0005, "default kept");
    assert_eq!(c.episodic.epochs, 100, "default kept");
    assert!(!c.episodic.use_critic);
    assert_eq!(c.episodic.hidden_activation, Activation::Relu);
    assert_eq!(c.projection_config().eps_mean, 0.05);
}

#[test]
fn unknown_fields_and_variants_are_rejected() {
    let err = toml::from_str::<AlgoConfig>("[bbrl_trpl]\nepsilon_mu = 0.1\n")
        .unwrap_err()
        .to_string();
    assert!(err.contains("epsilon_mu"), "{err}");
    let err = toml::from_str::<AlgoConfig>("[bbrl_ppo]\ntrust_region_loss_weight = 1.0\n")
        .unwrap_err()
        .to_string();
    assert!(err.contains("trust_region_loss_weight"), "{err}");
    assert!(toml::from_str::<AlgoConfig>("[sac]\n").is_err());
    assert!(toml::from_str::<AlgoConfig>("[bbrl_trpl]\nprojection = \"kullback\"\n").is_err());
}

#[test]
fn out_of_domain_values_name_their_field() {
    let field_of = |cfg: AlgoConfig| match cfg.validate() {
        Err(AlgoError::InvalidConfig { field, .. }) => field,
        other => panic!("expected an invalid-config error, got {other:?}"),
    };
    assert_eq!(
        field_of(AlgoConfig::Ppo(PpoConfig {
            num_envs: 7,
            ..Default::default()
        })),
        "number_samples"
    );
    assert_eq!(
        field_of(AlgoConfig::Ppo(PpoConfig {
            number_minibatches: 3,
            ..Default::default()
        })),
        "number_minibatches"
    );
    assert_eq!(
        field_of(AlgoConfig::Ppo(PpoConfig {
            discount: 1.5,
            ..Default::default()
        })),
        "discount"
    );
    assert_eq!(
        field_of(AlgoConfig::BbrlPpo(BbrlPpoConfig {
            episodic: EpisodicConfig {
                initial_std: 0.0,
                ..Default::default()
            },
            ..Default::default()
        })),
        "initial_std"
    );
    assert_eq!(
        field_of(AlgoConfig::BbrlTrpl(BbrlTrplConfig {
            epsilon_cov: -1.0,
            ..Default::default()
        })),
        "epsilon_cov"
    );
    assert_eq!(
        field_of(AlgoConfig::BbrlTrpl(BbrlTrplConfig {
            episodic: EpisodicConfig {
                number_samples: 1,
                ..Default::default()
            },
            ..Default::default()
        })),
        "number_samples"
    );
    assert_eq!(
        field_of(AlgoConfig::BbrlTrpl(BbrlTrplConfig {
            episodic: EpisodicConfig {
                hidden_layers_policy: vec![0],
                ..Default::default()
            },
            ..Default::default()
        })),
        "hidden_layers_policy"
    );
}
