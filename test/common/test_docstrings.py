"""fara_common.docstrings: the docstrings as plain text (--help) and as RST (API docs)."""

from __future__ import annotations

from fara_common.docstrings import plain_text, rst_lines


def test_plain_text_shows_what_the_roles_name() -> None:
    doc = ('The :class:`~fara_common.model.RobotModel` of :mod:`fara_common.model`, see '
           ':func:`the law <fara_controller.laws.proposed.ProposedLaw>`; ``|Y| < eps`` holds.\n'
           'Use::\n\n    fara run\n')
    assert plain_text(doc) == ('The RobotModel of fara_common.model, see the law; |Y| < eps '
                               'holds.\nUse:\n\n    fara run\n')


def test_plain_text_drops_a_detached_double_colon() -> None:
    assert plain_text('gives (continuous time) ::\n\n    s = 0\n') == \
        'gives (continuous time)\n\n    s = 0\n'


def test_rst_escapes_absolute_values_outside_literals() -> None:
    assert rst_lines(['max |e| and ``|Y|`` and :math:`|x|`']) == \
        ['max \\|e\\| and ``|Y|`` and :math:`|x|`']


def test_rst_keeps_emphasis_and_bullets_and_escapes_a_bare_star() -> None:
    assert rst_lines(['* the *sentinel* copy in DIR/figures/*.png']) == \
        ['* the *sentinel* copy in DIR/figures/\\*.png']


def test_rst_makes_an_indented_block_after_a_paragraph_literal() -> None:
    lines = ['As implemented, per joint:', '', '    Y = psi1 |e|^mu1', '    s = e', '',
             'where |e| is', '1. an item, eq 16 gives', '   (continuous time)', '',
             '       s_dot = |s|', '', '   not eq 18.']
    assert rst_lines(lines) == [
        'As implemented, per joint::', '', '    Y = psi1 |e|^mu1', '    s = e', '',
        'where \\|e\\| is', '1. an item, eq 16 gives', '   (continuous time) ::', '',
        '       s_dot = |s|', '', '   not eq 18.']


def test_rst_leaves_google_sections_to_napoleon() -> None:
    lines = ['Run it.', '', 'Args:', '    q: position (rad).', '', 'Returns:', '',
             '    the torque |tau| (N m).']
    out = rst_lines(lines)
    assert out[2] == 'Args:' and out[5] == 'Returns:'
    assert out[7] == '    the torque \\|tau\\| (N m).'  # not made a literal block


def test_plain_text_rewraps_paragraphs_but_not_indented_blocks() -> None:
    doc = ('The :class:`~fara_controller.nodes.controller_node.ControllerNode` named\n'
           '``fara_<law>`` with the safe torque ``clip(G_c(q) - D qd)`` applied.\n\n'
           '    ros2 run fara_controller smc --ros-args -p active:=false\n')
    out = plain_text(doc, width=40)
    assert out.split('\n\n')[0] == ('The ControllerNode named fara_<law> with\n'
                                    'the safe torque clip(G_c(q) - D qd)\napplied.')
    assert out.endswith('\n\n    ros2 run fara_controller smc --ros-args -p active:=false\n')


def test_rst_separates_a_list_from_a_construct_it_does_not_know() -> None:
    lines = ['1.-3. the stamp, judged', '   by the gate;', '4. the gap;', '5. the step.']
    assert rst_lines(lines) == ['1.-3. the stamp, judged', '   by the gate;', '', '4. the gap;',
                                '5. the step.']


def test_rst_leaves_an_inline_literal_across_two_lines_alone() -> None:
    lines = ['finite with ``|psi_hat| <=', '   max_estimate_nm`` on |every| joint']
    assert rst_lines(lines) == ['finite with ``|psi_hat| <=',
                                '   max_estimate_nm`` on \\|every\\| joint']
