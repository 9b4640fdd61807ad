# Sphinx configuration of this package's API documentation, built the ROS way by rosdoc2
# (`rosdoc2 build -p src/<package>`, as docs.ros.org does; scripts/docs builds every package).
# rosdoc2 wraps this file: it adds autodoc, intersphinx to the packages built before, the
# ROS documentation theme, and the package's name and version from package.xml.
# Every package's doc/conf.py is this same file (test/test_docs.py checks it).

extensions = [
    'sphinx.ext.napoleon',  # the docstrings' Google-style sections (Args:, Raises:)
    'fara_common.docstrings',  # plain-text equations as literal blocks, |e| escaped
]
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True  # a dataclass's Attributes: section, not a second entry per field
autodoc_default_options = {
    'members': True,
    'undoc-members': True,
    'show-inheritance': True,
    'ignore-module-all': True,  # a re-exported name is documented once, where it is defined
}
autodoc_member_order = 'bysource'
autodoc_typehints = 'signature'
autodoc_typehints_format = 'short'
autodoc_type_aliases = {'FloatArray': 'FloatArray'}  # numpy's alias, not its expansion
highlight_language = 'none'  # the literal blocks are equations, not Python
python_use_unqualified_type_names = True
copyright = 'the fara-fxsmc maintainers. License: Apache-2.0'
html_theme = 'sphinx_rtd_theme'
html_theme_options = {
    'collapse_navigation': False,
    'sticky_navigation': True,
    'navigation_depth': 4,
    'titles_only': False,
}

# Sphinx 9 shows an aliased type inside a generic as "TypeAliasForwardRef('FloatArray')": show
# its name, as it does outside one.
try:
    from sphinx.util.inspect import TypeAliasForwardRef

    TypeAliasForwardRef.__repr__ = lambda self: str(self.name)
except ImportError:  # another Sphinx: nothing to mend
    pass
