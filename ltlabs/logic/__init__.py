"""ltlabs.logic"""
