# %% [markdown]
# A notebook-style tour (run it cell by cell in Jupyter or VS Code, or as a script): run a scenario, draw
# one of its figures on your own matplotlib backend, and check its gains against the theorems' conditions.

# %%
import ricl

sc = ricl.scenario("ch5-kobuki")
cfg = sc.resolve(["horizon=5"])          # the same --set strings as the command line
result = sc.run(cfg)
summary = sc.summary(result)
print(f"min margin to the zone {summary['min_zone_margin_robot']:.3f} m, rms tracking error "
      f"{summary['rms_tracking_error']:.3f} m")

# %%
fig = ricl.plot(result, "paths")          # a matplotlib Figure: shown inline in a notebook
print("figure axes:", [ax.get_xlabel() for ax in fig.axes])

# %%
for verdict in sc.claims(result):
    print(f"{verdict.verdict:<20} {verdict.id}")

# %%
for doc in sc.gain_documents(cfg):        # the gain file `ricl check` reads, from this scenario's settings
    check = ricl.check(doc)
    print(doc["controller"], "holds" if check["holds"] else "FAILS",
          [c["id"] for c in check["conditions"] if not c["holds"]])
