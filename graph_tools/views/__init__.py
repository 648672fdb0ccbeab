"""graph_tools/views"""
