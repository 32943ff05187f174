"""ltlabs.geometry"""
