"""Run a built-in scenario with an override and print its claims' verdicts."""

from ricl.verify import scenarios


def main(name: str = "ch2-mds-plausible") -> list:
    sc = scenarios.get(name)
    cfg = sc.resolve(["weights.Q1=5.0", "adp.seed=3"])
    verdicts = sc.claims(sc.run(cfg))
    for v in verdicts:
        print(f"{v.verdict:<20} {v.id:<18} {v.detail}")
    return verdicts


if __name__ == "__main__":
    main()
