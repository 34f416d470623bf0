"""The public names the fuzz registry leaves out, each with its reason, and the packages it leaves out."""

from fuzz_cases_runs import HAS_MATPLOTLIB

# --- completeness: every public name is fuzzed, or exempt with its reason ---------------------------------

RECORDS = "a frozen record of results the package builds; its consumers are fuzzed with broken ones"
HARNESS = (
    "the conformance harness: driven with broken adapters and vector files by tests/test_conformance*.py"
)
EXEMPT = {
    **dict.fromkeys(
        [
            "MissionRecord",
            "StepRecord",
            "Evaluation",
            "TableRow",
            "ConsensusResult",
            "TrainingResult",
            "StoredPolicy",
            "RewardCase",
            "Variant",
            "Effect",
            "Contrast",
            "Study",
            "Gap",
        ],
        RECORDS,
    ),
    "read_bounded": "a file reader: oversized and sparse files in test_hostile_files.py",
    "open_regular": "the one reader's open: FIFOs, devices, folders in test_files_kept.py",
    "write_file": "the one writer: links and users' files in test_files_kept.py",
    "write_figure": "draws a matplotlib figure through write_file: test_plotting.py, test_sensitivity.py",
    "always": "a replace rule of write_file that answers True: test_files_kept.py",
    "is_marked_png": "the figure mark's check: test_cli_one_line.py (figures replaced only if refimpl's)",
    "marked_png": "the figure mark: takes refimpl's own PNG bytes; test_cli_one_line.py",
    "printable": "shows any text on one line: test_files_kept.py (the banner of train)",
    "signals_deferred": "a context manager of no argument: test_atomic_saves.py (saves killed mid-swap)",
    "blocked": "a context manager of signal numbers: test_shutdown.py (workers started under it)",
    "exit_on_signals": "installs the command line's start-up handlers: test_shutdown.py",
    "catch": "installs a signal handler unless the signal is ignored: test_cli_one_line.py",
    "note": "a worker's progress report, refused outside a pool: test_sweeps.py",
    "pool_map": "the local pool: its failures and interrupts in test_sweeps.py and test_shutdown.py",
    "locked_target": "check_target's checks, fuzzed, then the lock: test_files_kept.py",
    "read_json": "a file reader: deep and broken JSON in test_hostile_files.py",
    "read_network_file": "a file reader: hostile network files in test_hostile_files.py",
    "write_network_file": "QNetwork.save, fuzzed, is this function",
    "encode_layers": "QNetwork.to_bytes: takes only the checked layers of a QNetwork",
    "fail": "raises by design: it is how every check reports",
    "main": "the command line: driven with hostile input by test_cli_one_line.py",
    "register": "adds the sensitivity subcommand to main's parser: its errors, test_sensitivity.py",
    "guarded": "the command line's error handler: test_cli_one_line.py",
    "check_figure_targets": "the command line's --out check: test_cli_one_line.py",
    "write_marked_figures": "the command line's figure writer: test_cli_one_line.py",
    "check_memory": "the command line's size check: test_cli_one_line.py",
    "available_memory": "takes no argument",
    "Terminated": "an exception class",
    "PolicyError": "an exception class",
    "DecisionRule": "a typing Protocol, not callable code",
    "Learners": "the state of one training run, built only by train() and train_batched(), both fuzzed",
    "StackedMemories": "the training twin's replay memories, built only by train_batched (fuzzed) from a "
    "checked config",
    "TrainingState": "a training twin's state, made by capture(); its reader is driven with damaged and "
    "hostile files by test_training_checkpoints.py",
    "capture": "reads the training twin's own objects between two batches: through train_batched with a "
    "checkpoint, test_training_checkpoints.py",
    "resume": "puts a checked checkpoint into a training twin's fresh objects: damaged checkpoints in "
    "test_training_checkpoints.py",
    "ReplayMemory": "part of a training run's state, built only by train(), fuzzed",
    "q_target": "a training kernel fed only by train() with checked arrays; train is fuzzed",
    "decide": "mission plumbing exported for the twin (issue 13 §2 stops exporting it)",
    "twin_can_run": "the twin's own decision which rules it batches (issue 13 §2), fuzzed through table_one",
    "Reading": "a record of one selectable reading (a NamedTuple of the readings table)",
    "Consensus": "a typing Literal of the consensus rule names, not callable code",
    "memory_capacity": "a one-line reading of a TrainingConfig, which is fuzzed",
    "assign_team": "the mission's team check, fuzzed through run_mission and Mission (team and pse_rooms)",
    "Layout": "built by the mission from checked sizes (Layout.check_sizes); fuzzed through Mission",
    "check_model": "the model check every policy runs: fuzzed through QPolicy.act and Greedy.act",
    "require_scenarios": "the reproduce check: test_policy_store.py, test_a_missing_scenario_is_refused…",
    "VariantResult": RECORDS,
    "check": "runs the command line in child processes under each BLAS kernel: tests/test_portability.py",
    "variants": "reads the CPU's flags (or the ones given): tests/test_portability.py",
    "cpu_flags": "parses /proc/cpuinfo text: tests/test_portability.py",
    "one_blas_thread": "takes no argument",
    "progress_bar": "the command line's progress on stderr: test_cli_output.py",
    **dict.fromkeys(
        ["BMTies", "Drift", "EndTour", "HomeTours", "Model20", "RankTies"],
        "a typing Literal of a model reading's values, not callable code",
    ),
    "CliError": "an exception class",
    "figure_class": "imports matplotlib's Figure on first use, naming the extra: test_optional_extras.py",
    "SeedRow": RECORDS,
    "format_seed_study": "formats the SeedRow records seed_rows builds: tests/test_training_seeds.py",
    "policy_sets": "trains or reads one policy set per training seed: tests/test_training_seeds.py",
    "seed_rows": "evaluates the policy sets policy_sets returns: tests/test_training_seeds.py",
    "paper_difference": "takes an Effect record of a run study and refuses any other: test_sensitivity.py",
    "Engine": "a typing Literal of the engine names, not callable code",
    "draw_mission": "the draw schedule both engines share: fuzzed through run_mission and Mission (rng)",
    "Parser": "the command line's parser class: one-line usage errors in test_cli_one_line.py",
    "formatter": "the help formatter of every command's parser: test_cli_output.py",
    "mission_options": "adds the reading flags to a parser: test_cli_output.py, test_catalogue.py",
    "profile_options": "adds --profile and --set to a parser: test_readings_cli.py",
    "settings": "reads parsed --set pairs: driven with hostile input by test_cli_one_line.py",
    "chosen_readings": "reads parsed flags, checked by refimpl.readings.profile (fuzzed)",
    "chosen_options": "reads parsed flags into MissionOptions keywords; MissionOptions is fuzzed",
    "RewardOf1": "the reward half of FireSearch, which inherits it: fuzzed through FireSearch's methods",
}

NEEDS_PLOT = "draws with matplotlib, the plot extra, absent here: fuzzed where it is installed"
if not HAS_MATPLOTLIB:
    EXEMPT |= dict.fromkeys(["plot_mission", "write_figures", "write_heatmap"], NEEDS_PLOT)


EXEMPT_PACKAGES = {
    "refimpl.conformance": HARNESS,
    "refimpl.fast.kernels": "unchecked kernels, package-internal (issue 13 §2): callers check first",
    "refimpl.paper": "the paper's index as data and its lookups, held against the docs by its own test",
    "refimpl.products": "unchecked arithmetic (A-263): its callers check first; tests/test_products.py",
}
