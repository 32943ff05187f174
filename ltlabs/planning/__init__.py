"""ltlabs.planning"""
