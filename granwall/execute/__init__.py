"""granwall.execute"""
