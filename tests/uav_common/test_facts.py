"""The mission facts (uav_common.facts): one declaration, one turn-rate rule, in every schema."""

from dataclasses import fields

import pytest

from backstep_tracker.config import TrackerConfig
from ph_planner.config import PlannerConfig
from uav_common import facts
from uav_sim.config import SimConfig
from vo_avoider.config import AvoiderConfig

#: Which facts each node's schema reads (uav_common.facts' table).
READS = {SimConfig: {'safety_radius', 'cruise_speed', 'yaw_rate_limit'},
         PlannerConfig: set(facts.FACTS),
         AvoiderConfig: set(facts.FACTS),
         TrackerConfig: {'cruise_speed', 'yaw_rate_limit'}}


@pytest.mark.parametrize('schema', list(READS), ids=lambda s: s.__name__)
def test_every_schema_declares_its_facts_alike(schema):
    own = {f.name: f for f in fields(schema)}
    assert set(facts.FACTS) & set(own) == READS[schema]
    assert not set(facts.RENAMED) & set(own)            # the old names are gone
    for name in READS[schema]:
        meta = own[name].metadata
        ref = getattr(facts, name)().metadata
        # one range and one unit everywhere (the doc may say what this node does with it)
        assert meta['range'] == ref['range'] and meta['kind'] == ref['kind']
        assert meta['doc'].endswith(ref['doc'][ref['doc'].rindex('('):])


def test_the_turn_rate_rule_takes_the_limit_and_refuses_beyond_it():
    facts.check_turn_rate(0.01, 50.0, 0.5)              # exactly the limit: flyable
    facts.check_turn_rate(0.012, 50.0, 0.6)
    with pytest.raises(ValueError) as info:
        facts.check_turn_rate(0.0121, 50.0, 0.6, 'node p: ')
    msg = str(info.value)
    for word in ('node p: kappa_max 0.0121', 'cruise_speed 50', '0.605 rad/s',
                 'yaw_rate_limit 0.6', '<= 0.012'):
        assert word in msg, (word, msg)


def test_the_planner_refuses_a_curvature_its_vehicle_cannot_turn():
    assert PlannerConfig().kappa_max * PlannerConfig().cruise_speed == pytest.approx(0.5)
    with pytest.raises(ValueError, match='more than the yaw_rate_limit 0.5'):
        PlannerConfig(kappa_max=0.02)
    with pytest.raises(ValueError, match='more than the yaw_rate_limit 0.5'):
        PlannerConfig().updated({'cruise_speed': 60.0})
    assert PlannerConfig(kappa_max=0.02, yaw_rate_limit=1.0).kappa_max == 0.02


def test_a_replaced_name_is_hinted():
    assert facts.renamed_hint('speed') == ' (renamed cruise_speed)'
    assert facts.renamed_hint('omega_max') == ' (renamed yaw_rate_limit)'
    assert facts.renamed_hint('kapa_max') == ''
