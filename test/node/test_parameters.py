"""Unit tests of parameter declaration and validation (an rclpy node, not spinning)."""

from pathlib import Path

import pytest
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter

from rover_wbc.controller_config import PARAMETERS
from rover_wbc.exceptions import ConfigError
from rover_wbc.nodes.parameters import NODE_PARAMETERS, NodeParameters, descriptor_for


@pytest.fixture(scope='module')
def context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=0)
    yield ctx
    rclpy.shutdown(context=ctx)


@pytest.fixture()
def node(context):
    n = Node('wbc_node', context=context, start_parameter_services=False)
    yield n
    n.destroy_node()


def make(context, overrides=(), guard=None):
    n = Node('wbc_node', context=context, start_parameter_services=False,
             parameter_overrides=list(overrides))
    return n, NodeParameters(n, platform_mode_guard=guard)


def test_every_parameter_declared_with_descriptor(node):
    params = NodeParameters(node)
    for spec in PARAMETERS + NODE_PARAMETERS:
        assert node.has_parameter(spec.name)
        d = node.describe_parameter(spec.name)
        assert d.read_only == spec.read_only
        if spec.unit:
            assert f'[{spec.unit}]' in d.description
    d = node.describe_parameter('limits.v_ref_max')
    assert d.floating_point_range[0].from_value == pytest.approx(1e-3)
    assert 'exactly 3 elements' in node.describe_parameter('task.k_trans').additional_constraints
    assert params.config.limits.v_ref_max == 0.5
    assert params.values['loop.rate'] == 1000.0


def test_valid_change_pending_until_cycle_boundary(node):
    params = NodeParameters(node)
    result = node.set_parameters([Parameter('task.k_trans', value=[500.0, 600.0, 700.0]),
                                  Parameter('input.odom_timeout', value=0.2)])
    assert all(r.successful for r in result)
    assert params.config.task.k_trans == (750.0, 750.0, 750.0)  # not applied yet
    update = params.take_pending()
    assert update.config.task.k_trans == (500.0, 600.0, 700.0)
    assert update.node_values == {'input.odom_timeout': 0.2}
    assert params.config.task.k_trans == (500.0, 600.0, 700.0)
    assert params.values['input.odom_timeout'] == 0.2
    assert params.take_pending() is None


@pytest.mark.parametrize('name, value, match', [
    ('task.k_trans', [1.0, 2.0, -3.0], 'below the minimum'),
    ('task.k_trans', [1.0, 2.0], 'expected 3 values'),
    ('limits.v_ref_max', 30.0, 'out of range'),
    ('loop.rate', 100.0, 'read-only'),
    ('control_mode', 'joint', 'read-only'),
    ('platform_mode', 'sideways', 'not one of'),
    ('task.zeta', 'high', 'Wrong parameter type'),
])
def test_invalid_change_refused_and_old_value_kept(node, name, value, match):
    params = NodeParameters(node)
    old = node.get_parameter(name).value
    result = node.set_parameters([Parameter(name, value=value)])[0]
    assert not result.successful
    assert match in result.reason
    assert node.get_parameter(name).value == old
    assert params.take_pending() is None


def test_cross_parameter_consistency_checked(node):
    node_params = NodeParameters(node)
    result = node.set_parameters([Parameter('limits.v_eps', value=0.5)])[0]
    assert not result.successful and 'v_ref_max' in result.reason
    assert node_params.take_pending() is None


def test_platform_mode_guard(context):
    calls = []

    def guard(mode):
        calls.append(mode)
        return 'platform moving' if len(calls) == 1 else ''

    n, params = make(context, guard=guard)
    try:
        r = n.set_parameters([Parameter('platform_mode', value='velocity')])[0]
        assert not r.successful and 'platform moving' in r.reason
        r = n.set_parameters([Parameter('platform_mode', value='velocity')])[0]
        assert r.successful
        assert params.take_pending().config.platform_mode.value == 'velocity'
        assert calls == ['velocity', 'velocity']
    finally:
        n.destroy_node()


def test_integer_overrides_of_doubles_accepted(context):
    n, params = make(context, [Parameter('limits.v_ref_max', value=1),
                               Parameter('task.k_rot', value=[10, 20, 30])])
    try:
        assert params.config.limits.v_ref_max == 1.0
        assert params.config.task.k_rot == (10.0, 20.0, 30.0)
    finally:
        n.destroy_node()


def test_invalid_start_up_values_raise_config_error(context):
    with pytest.raises(ConfigError):
        make(context, [Parameter('task.k_trans', value=[1.0, -1.0, 1.0])])
    with pytest.raises(ConfigError, match='loop.trigger'):
        make(context, [Parameter('loop.trigger', value='sometimes')])


def test_descriptor_for_string_choices():
    spec = next(p for p in NODE_PARAMETERS if p.name == 'loop.trigger')
    d = descriptor_for(spec)
    assert 'one of timer, state' in d.additional_constraints and d.read_only


def test_docs_list_every_parameter():
    text = (Path(__file__).resolve().parents[2] / 'docs' / 'wbc_node.md').read_text()
    missing = [p.name for p in PARAMETERS + NODE_PARAMETERS if f'`{p.name}`' not in text]
    assert not missing
