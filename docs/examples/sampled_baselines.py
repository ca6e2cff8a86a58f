"""ProMP and ProDMP as the issue words them: each execution draws one trajectory from the learned
distribution, where the five methods' ProMP and ProDMP execute the mean (``HYPER.baseline_execution``).

    poempel experiments --method ProMP-s=docs/examples/sampled_baselines.py:train_promp \\
                        --method ProDMP-s=docs/examples/sampled_baselines.py:train_prodmp

Each model is fitted once per experiment, on the same training set and with the same
hyper-parameters as the built-in column (``methods.fit_model``); ``draw(rng)`` then samples one
trajectory with the contender's own generator, so the seven executions differ. The measured
trade-off is in docs/diagnosis.md, "Sampled baselines".
"""
import dataclasses

from poempel_sim.experiments import methods
from poempel_sim.experiments.hyper import HYPER

#: The built-in hyper-parameters, but executing a sample instead of the mean.
SAMPLED = dataclasses.replace(HYPER, baseline_execution="sample")


def _trainer(method):
    def train(demos):
        demos = list(demos)
        data = methods.training_set(demos, align=SAMPLED.align)
        model = methods.fit_model(method, data, SAMPLED, demos=demos)

        def draw(rng):
            return methods.make_policy(method, model, rng, SAMPLED, data=data)
        return draw
    train.__doc__ = f"Fit a {method} to the demonstrations; each draw executes one sampled trajectory."
    return train


train_promp = _trainer("ProMP")
train_prodmp = _trainer("ProDMP")
