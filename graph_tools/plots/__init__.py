"""graph_tools/plots"""
