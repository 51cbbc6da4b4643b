//! Every experiment file in `configs/` parses (unknown fields are errors) and carries
//! the appendix tables' values, as cleaned in the specification's hyper-parameter tables.

use bbrl_tests::workspace_root;
use bench::config::{Activation, Covariance, ExperimentConfig, Method, table_configs};

fn load(table: u8, method: &str) -> ExperimentConfig {
    let path = workspace_root().join(format!("configs/table{table}/{method}.toml"));
    ExperimentConfig::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_config_file_parses() {
    let mut count = 0;
    for table in 1..=6u8 {
        let configs = table_configs(&workspace_root().join("configs"), table).unwrap();
        let methods: Vec<Method> = configs.iter().map(|(_, c)| c.method).collect();
        let expected = if table <= 3 { 4 } else { 3 };
        assert_eq!(
            methods.len(),
            expected,
            "table {table}: methods {methods:?}"
        );
        for (path, config) in &configs {
            assert_eq!(config.table, table, "{}", path.display());
            let stem = path.file_stem().unwrap().to_str().unwrap();
            assert_eq!(stem, config.method.slug(), "{}", path.display());
        }
        count += configs.len();
    }
    assert_eq!(count, 21);
}

#[test]
fn table_values_match_the_appendix() {
    let trpl = load(2, "bbrl_trpl");
    assert_eq!(trpl.hyper.number_samples, 160);
    assert_eq!(
        (trpl.hyper.eps_mean, trpl.hyper.eps_cov),
        (Some(0.005), Some(0.0005))
    );
    assert_eq!(trpl.hyper.trust_region_loss_weight, Some(25.0));
    assert_eq!(trpl.hyper.learning_rate, 1e-4);
    assert_eq!(trpl.hyper.hidden_layers_policy, vec![128, 128]);
    assert_eq!(trpl.hyper.hidden_layers_critic, Some(vec![32, 32]));
    assert_eq!(
        (trpl.hyper.basis_functions, trpl.hyper.zero_basis),
        (Some(5), Some(1))
    );
    assert_eq!(trpl.tasks.len(), 3);

    let ppo = load(2, "ppo");
    assert_eq!(ppo.hyper.number_samples, 16000);
    assert_eq!(ppo.hyper.number_minibatches, Some(40));
    assert_eq!(ppo.hyper.hidden_layers_policy, vec![256, 256]);
    assert_eq!(ppo.hyper.ratio_clip, Some(0.2));
    assert_eq!(ppo.hyper.gae_lambda, Some(0.95));

    let reacher = load(1, "bbrl_trpl");
    assert_eq!(
        (reacher.hyper.eps_mean, reacher.hyper.eps_cov),
        (Some(0.05), Some(0.0005))
    );
    assert_eq!(reacher.hyper.number_samples, 64);
    assert!(!reacher.hyper.use_critic);

    let mw = load(3, "bbrl_ppo");
    assert_eq!(mw.hyper.hidden_activation, Activation::Relu);
    assert_eq!(mw.hyper.number_samples, 16);

    let hopper = load(4, "bbrl_trpl");
    assert_eq!(hopper.hyper.learning_rate, 5e-5);
    assert_eq!(hopper.hyper.number_samples, 320);

    let beer = load(5, "bbrl_trpl");
    assert_eq!(
        (beer.hyper.basis_functions, beer.hyper.zero_basis),
        (Some(2), Some(2))
    );

    let tt = load(6, "bbrl_trpl");
    assert_eq!(
        (tt.hyper.eps_mean, tt.hyper.eps_cov),
        (Some(0.0005), Some(0.00005))
    );
    assert_eq!(tt.hyper.hidden_layers_policy, vec![256]);
    assert_eq!(tt.hyper.zero_goal_basis, Some(1));
}

#[test]
fn ndp_is_present_and_supported_on_tables_1_to_3() {
    for table in 1..=3 {
        let ndp = load(table, "ndp");
        assert!(
            ndp.unsupported.is_none(),
            "table {table}: {:?}",
            ndp.unsupported
        );
        assert!(ndp.hyper.weight_scale.is_some() && ndp.hyper.basis_functions == Some(5));
    }
    assert!(load(2, "bbrl_trpl").unsupported.is_none());
}

#[test]
fn unknown_fields_and_bad_values_are_rejected() {
    let path = workspace_root().join("configs/table2/bbrl_trpl.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let typo = text.replace("eps_mean =", "eps_mena =");
    let err = ExperimentConfig::parse(&typo).unwrap_err();
    assert!(err.contains("eps_mena"), "{err}");
    let negative = text.replace("learning_rate = 0.0001", "learning_rate = -1.0");
    let err = ExperimentConfig::parse(&negative).unwrap_err();
    assert!(err.contains("learning_rate"), "{err}");
    let missing = text.replace("eps_cov = 0.0005\n", "");
    assert!(ExperimentConfig::parse(&missing).is_err());
}

/// Checks that the variant folder `folder` holds exactly `methods`' files of `table`,
/// each the table's default file with `row` applied to it and its own title: a variant
/// changes only the rows it is about.
fn assert_variant_changes_only(
    folder: &str,
    table: u8,
    methods: &[Method],
    row: &dyn Fn(&mut ExperimentConfig),
) {
    let configs = table_configs(&workspace_root().join(folder), table).unwrap();
    let found: Vec<Method> = configs.iter().map(|(_, c)| c.method).collect();
    assert_eq!(found, methods, "{folder}");
    for (path, config) in configs {
        let mut base = load(table, config.method.slug());
        assert_ne!(base, config, "{}", path.display());
        row(&mut base);
        base.title = config.title.clone();
        assert_eq!(base, config, "{}", path.display());
    }
}

/// Table 3's black-box columns default to weight scale 10 (a documented deviation), and
/// the literal-weight-scale-1 variant differs from them only in `weight_scale` (and the
/// title); `reproduce` finds exactly those two methods in it.
#[test]
fn the_literal_weight_scale_variant_changes_only_the_weight_scale() {
    for method in ["bbrl_ppo", "bbrl_trpl"] {
        assert_eq!(load(3, method).hyper.weight_scale, Some(10.0));
    }
    let folder = "configs/variants/literal-weight-scale-1";
    assert_variant_changes_only(folder, 3, &[Method::BbrlPpo, Method::BbrlTrpl], &|c| {
        c.hyper.weight_scale = Some(1.0)
    });
    for (_, config) in table_configs(&workspace_root().join(folder), 3).unwrap() {
        assert!(
            config.title.ends_with("literal weight scale 1"),
            "{}",
            config.title
        );
    }
}

/// The weight-scale variants of tables 4 and 5: hopper jump at weight scale 10 (its
/// default keeps the literal 1) and beer pong at the literal 1 (its default is 0.3, a
/// documented deviation) change only the weight scale.
#[test]
fn the_weight_scale_variants_of_tables_4_and_5_change_only_the_weight_scale() {
    for method in ["bbrl_ppo", "bbrl_trpl"] {
        assert_eq!(load(4, method).hyper.weight_scale, Some(1.0));
        assert_eq!(load(5, method).hyper.weight_scale, Some(0.3));
    }
    let both = [Method::BbrlPpo, Method::BbrlTrpl];
    // Made against the literal 2 s primitive (see the primitive-duration test).
    assert_variant_changes_only("configs/variants/weight-scale-10", 4, &both, &|c| {
        c.hyper.weight_scale = Some(10.0);
        c.hyper.primitive_tau = None;
    });
    assert_variant_changes_only("configs/variants/literal-weight-scale-1", 5, &both, &|c| {
        c.hyper.weight_scale = Some(1.0)
    });
}

/// The diagnostic variant of Table 3's BBRL-TRPL column (literal weight scale 1, initial
/// std 10) differs from the default file only in those two rows and the title.
#[test]
fn the_initial_std_variant_changes_only_scale_and_std() {
    assert_eq!(load(3, "bbrl_trpl").hyper.initial_std, 1.0);
    assert_variant_changes_only(
        "configs/variants/weight-scale-1-initial-std-10",
        3,
        &[Method::BbrlTrpl],
        &|c| {
            c.hyper.weight_scale = Some(1.0);
            c.hyper.initial_std = 10.0;
        },
    );
}

/// The budget variant of Table 3's BBRL-TRPL column (2e7 interactions per task) differs
/// from the default file only in its paper budget and the title.
#[test]
fn the_metaworld_budget_variant_changes_only_the_paper_budget() {
    assert_eq!(load(3, "bbrl_trpl").budget.paper_interactions, 10_000_000);
    assert_variant_changes_only(
        "configs/variants/metaworld-2e7",
        3,
        &[Method::BbrlTrpl],
        &|c| c.budget.paper_interactions = 20_000_000,
    );
}

/// The diagnostic variant of Table 6's BBRL-TRPL column differs from the table's file
/// only in its two trust-region bounds (ten times the table's) and the title.
#[test]
fn the_table6_bounds_variant_changes_only_the_two_bounds() {
    let base = load(6, "bbrl_trpl");
    assert_eq!(
        (base.hyper.eps_mean, base.hyper.eps_cov),
        (Some(0.0005), Some(5e-5))
    );
    assert_variant_changes_only(
        "configs/variants/trpl-bounds-x10",
        6,
        &[Method::BbrlTrpl],
        &|c| {
            c.hyper.eps_mean = Some(0.005);
            c.hyper.eps_cov = Some(5e-4);
        },
    );
}

/// The diagnostic variant of Table 4's BBRL-TRPL column differs from the table's file
/// only in its two trust-region bounds (ten times the table's) and the title.
#[test]
fn the_table4_bounds_variant_changes_only_the_two_bounds() {
    let base = load(4, "bbrl_trpl");
    assert_eq!(
        (base.hyper.eps_mean, base.hyper.eps_cov),
        (Some(0.005), Some(5e-4))
    );
    assert_variant_changes_only(
        "configs/variants/trpl-bounds-x10",
        4,
        &[Method::BbrlTrpl],
        &|c| {
            c.hyper.eps_mean = Some(0.05);
            c.hyper.eps_cov = Some(5e-3);
            // Made against the literal 2 s primitive (see the primitive-duration test).
            c.hyper.primitive_tau = None;
        },
    );
}

/// The full-covariance variants of tables 4 and 5 differ from the tables' files only in
/// the `covariance` row (absent, i.e. diagonal, in every shipped column) and the title.
#[test]
fn the_full_covariance_variants_change_only_the_covariance() {
    for (table, method) in [(4, "bbrl_trpl"), (5, "bbrl_trpl"), (5, "bbrl_ppo")] {
        assert_eq!(load(table, method).hyper.covariance, None);
    }
    let folder = "configs/variants/full-covariance";
    // Made against the literal 2 s primitive (see the primitive-duration test).
    assert_variant_changes_only(folder, 4, &[Method::BbrlTrpl], &|c| {
        c.hyper.covariance = Some(Covariance::Full);
        c.hyper.primitive_tau = None;
    });
    assert_variant_changes_only(folder, 5, &[Method::BbrlPpo, Method::BbrlTrpl], &|c| {
        c.hyper.covariance = Some(Covariance::Full)
    });
}

/// Table 4's black-box columns play the primitive over 0.8 s (`primitive_tau`, a
/// documented deviation; every other table keeps the task's primitive over the whole
/// episode). The literal variant differs from them only in that row (absent: the whole
/// 2 s) and the title; the folder the first 0.8 s runs were made with equals the
/// defaults but for its title.
#[test]
fn table4_plays_the_primitive_over_0_8_s_and_the_literal_variant_over_2_s() {
    for method in ["bbrl_trpl", "bbrl_ppo"] {
        assert_eq!(load(4, method).hyper.primitive_tau, Some(0.8));
    }
    for table in [1, 2, 3, 5, 6] {
        for method in ["bbrl_trpl", "bbrl_ppo"] {
            assert_eq!(
                load(table, method).hyper.primitive_tau,
                None,
                "table {table}"
            );
        }
    }
    let both = [Method::BbrlPpo, Method::BbrlTrpl];
    assert_variant_changes_only("configs/variants/literal-primitive-2s", 4, &both, &|c| {
        c.hyper.primitive_tau = None
    });
    assert_variant_changes_only("configs/variants/primitive-tau-0.8", 4, &both, &|_| {});
}

/// The two readings of Table 2 that runs have to decide (docs/reproduce.md): each
/// variant differs from the table's file only in its one row and the title.
#[test]
fn the_table2_reading_variants_change_only_their_row() {
    assert_variant_changes_only(
        "configs/variants/no-critic-clip",
        2,
        &[Method::BbrlPpo],
        &|c| c.hyper.critic_clip = Some(0.0),
    );
    assert_variant_changes_only(
        "configs/variants/ppo-160000-samples",
        2,
        &[Method::Ppo, Method::Ndp],
        &|c| c.hyper.number_samples = 160_000,
    );
}

/// Every row either acts or is refused: a row the method does not read (here PPO's
/// `ratio_clip` in a BBRL-TRPL file, a critic row without a critic, a movement-primitive
/// row in a PPO file) is a load error naming the row, and PPO cannot be told to drop its
/// critic.
#[test]
fn a_row_the_method_does_not_read_is_refused_by_name() {
    let read = |table: u8, method: &str| {
        let path = workspace_root().join(format!("configs/table{table}/{method}.toml"));
        std::fs::read_to_string(path).unwrap()
    };
    let trpl = read(2, "bbrl_trpl");
    let with_clip = trpl.replace("[hyper]\n", "[hyper]\nratio_clip = 0.2\n");
    assert_ne!(with_clip, trpl, "the file has a [hyper] table");
    let err = ExperimentConfig::parse(&with_clip).unwrap_err();
    assert!(
        err.contains("hyper.ratio_clip") && err.contains("BBRL-TRPL"),
        "{err}"
    );

    let table1 = read(1, "bbrl_trpl");
    assert!(
        table1.contains("use_critic = false"),
        "Table 1's BBRL-TRPL has no critic"
    );
    let with_critic_row = table1.replace("[hyper]\n", "[hyper]\nlr_critic = 0.001\n");
    let err = ExperimentConfig::parse(&with_critic_row).unwrap_err();
    assert!(err.contains("hyper.lr_critic"), "{err}");

    let ppo = read(2, "ppo");
    let with_basis = ppo.replace("[hyper]\n", "[hyper]\nbasis_functions = 5\n");
    let err = ExperimentConfig::parse(&with_basis).unwrap_err();
    assert!(err.contains("hyper.basis_functions"), "{err}");
    let no_critic = ppo.replace("use_critic = true", "use_critic = false");
    assert_ne!(no_critic, ppo);
    let err = ExperimentConfig::parse(&no_critic).unwrap_err();
    assert!(err.contains("use_critic"), "{err}");
}
