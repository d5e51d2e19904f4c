"""The example plugin under tslp's conformance kit, as any plugin's own tests would run it."""

from functools import partial

from tslp_core.testing import parametrize_with_checks, policy_checks, prior_checks

from tslp_example.policy import Boltzmann
from tslp_example.prior import CentrePrior


@parametrize_with_checks(
    policy_checks(Boltzmann) + policy_checks(partial(Boltzmann, tau=1.0, S=0.0)) + prior_checks(CentrePrior)
)
def test_conformance(check):
    check()


def test_the_registered_components_conform_too():
    """Installed, the plugin's names resolve through tslp's registry."""
    for check in policy_checks("boltzmann:tau=0.2") + prior_checks("centre"):
        check()
